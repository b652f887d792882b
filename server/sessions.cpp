#include "server/sessions.h"

#include <random>

namespace slv::server {
namespace {

std::string random_id() {
  static std::mutex mutex;
  static std::random_device device;
  static std::mt19937_64 rng((uint64_t(device()) << 32) ^ device());
  std::lock_guard<std::mutex> lock(mutex);
  static constexpr char kHex[] = "0123456789abcdef";
  std::string id;
  for (int i = 0; i < 2; ++i) {
    const uint64_t bits = rng();
    for (int s = 60; s >= 0; s -= 4) id += kHex[(bits >> s) & 0xf];
  }
  return id;
}

}  // namespace

SessionStore::SessionStore(size_t max_sessions, std::chrono::milliseconds idle_ttl)
    : max_sessions_(max_sessions), ttl_(idle_ttl) {}

void SessionStore::evict_expired(SteadyClock::time_point now) {
  for (auto it = sessions_.begin(); it != sessions_.end();) {
    if (now - it->second->last_used > ttl_) {
      it = sessions_.erase(it);
      ++evicted_;
    } else {
      ++it;
    }
  }
}

std::shared_ptr<Session> SessionStore::create(EpisodeState state, nlohmann::json regression) {
  auto session = std::make_shared<Session>();
  session->state = std::move(state);
  session->regression = std::move(regression);
  std::lock_guard<std::mutex> lock(mutex_);
  const auto now = SteadyClock::now();
  session->created = session->last_used = now;
  evict_expired(now);
  while (!sessions_.empty() && sessions_.size() >= max_sessions_) {
    auto oldest = sessions_.begin();
    for (auto it = sessions_.begin(); it != sessions_.end(); ++it)
      if (it->second->last_used < oldest->second->last_used) oldest = it;
    sessions_.erase(oldest);
    ++evicted_;
  }
  do session->id = random_id();
  while (sessions_.count(session->id));
  sessions_[session->id] = session;
  return session;
}

std::shared_ptr<Session> SessionStore::find(const std::string& id) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto now = SteadyClock::now();
  evict_expired(now);
  const auto it = sessions_.find(id);
  if (it == sessions_.end()) return nullptr;
  it->second->last_used = now;
  return it->second;
}

bool SessionStore::erase(const std::string& id) {
  std::lock_guard<std::mutex> lock(mutex_);
  return sessions_.erase(id) > 0;
}

size_t SessionStore::size() {
  std::lock_guard<std::mutex> lock(mutex_);
  evict_expired(SteadyClock::now());
  return sessions_.size();
}

size_t SessionStore::evicted() {
  std::lock_guard<std::mutex> lock(mutex_);
  return evicted_;
}

}  // namespace slv::server
