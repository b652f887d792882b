#include "server/sessions.h"

#include <random>

namespace slv::server {
std::string random_hex(int digits) {
  // From the operating system's generator (getrandom on Linux): session ids are the only key to a
  // session, and a seeded generator's outputs can be predicted from earlier ones.
  thread_local std::random_device device;
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  while (int(out.size()) < digits) {
    const uint32_t bits = device();
    for (int s = 28; s >= 0 && int(out.size()) < digits; s -= 4) out += kHex[(bits >> s) & 0xf];
  }
  return out;
}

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
  do session->id = random_hex(32);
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
