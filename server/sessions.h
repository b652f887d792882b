// Server-held sessions (POST /v1/sessions): each keeps its episode state between steps. The store
// is bounded in count and evicts sessions idle for longer than the TTL, and, when full, the one
// idle the longest. A session's steps run one at a time (its own mutex), so two clients stepping
// the same session cannot interleave its LSTM state.
#pragma once

#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

#include "server/engine.h"

namespace slv::server {

using SteadyClock = std::chrono::steady_clock;

// `digits` random hex digits from the operating system: session and request ids.
std::string random_hex(int digits);

struct Session {
  std::string id;
  EpisodeState state;         // guarded by step_mutex
  nlohmann::json regression;  // what POST /v1/sessions answered, for GET
  std::mutex step_mutex;
  SteadyClock::time_point created, last_used;  // last_used guarded by the store's mutex
};

class SessionStore {
 public:
  SessionStore(size_t max_sessions, std::chrono::milliseconds idle_ttl);

  // A new session with a fresh random id (32 hex digits).
  std::shared_ptr<Session> create(EpisodeState state, nlohmann::json regression);
  // nullptr for an unknown, deleted or expired id; marks the session used.
  std::shared_ptr<Session> find(const std::string& id);
  bool erase(const std::string& id);
  size_t size();
  // Sessions evicted so far (expired or pushed out).
  size_t evicted();

 private:
  void evict_expired(SteadyClock::time_point now);

  const size_t max_sessions_;
  const std::chrono::milliseconds ttl_;
  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<Session>> sessions_;
  size_t evicted_ = 0;
};

}  // namespace slv::server
