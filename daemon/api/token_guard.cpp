#include "daemon/api/token_guard.hpp"

#include <algorithm>
#include <cmath>

namespace amb::daemon {

namespace {
void drop_expired(std::deque<TokenGuard::Clock::time_point>& d, TokenGuard::Clock::time_point now,
                  std::chrono::seconds window) {
  while (!d.empty() && now - d.front() >= window) d.pop_front();
}
}  // namespace

int TokenGuard::retry_after_s(const std::string& client, Clock::time_point now) {
  std::lock_guard lock(mutex_);
  auto it = failures_.find(client);
  if (it == failures_.end()) return 0;
  drop_expired(it->second, now, options_.window);
  if (static_cast<int>(it->second.size()) < options_.max_failures) return 0;
  const double wait_s = std::chrono::duration<double>(it->second.front() + options_.window - now).count();
  return std::max(1, static_cast<int>(std::ceil(wait_s)));
}

bool TokenGuard::record_failure(const std::string& client, Clock::time_point now) {
  std::lock_guard lock(mutex_);
  if (failures_.size() >= options_.max_clients && failures_.count(client) == 0) forget_old_locked(now);
  auto& d = failures_[client];
  drop_expired(d, now, options_.window);
  d.push_back(now);
  while (static_cast<int>(d.size()) > options_.max_failures) d.pop_front();
  return static_cast<int>(d.size()) == options_.max_failures;
}

void TokenGuard::forget_old_locked(Clock::time_point now) {
  for (auto it = failures_.begin(); it != failures_.end();) {
    drop_expired(it->second, now, options_.window);
    it = it->second.empty() ? failures_.erase(it) : std::next(it);
  }
  while (failures_.size() >= options_.max_clients) {
    auto oldest = std::min_element(failures_.begin(), failures_.end(),
                                   [](const auto& a, const auto& b) { return a.second.back() < b.second.back(); });
    failures_.erase(oldest);
  }
}

bool TokenGuard::touch_due(std::int64_t id, Clock::time_point now) {
  std::lock_guard lock(mutex_);
  auto [it, fresh] = touched_.try_emplace(id, now);
  if (fresh) return true;
  if (now - it->second < options_.touch_interval) return false;
  it->second = now;
  return true;
}

}  // namespace amb::daemon
