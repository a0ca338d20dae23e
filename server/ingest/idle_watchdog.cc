#include "server/ingest/idle_watchdog.h"

#include <algorithm>
#include <utility>

#include "absl/time/clock.h"

namespace calib::server {

IdleWatchdog::Watch::~Watch() {
  std::lock_guard<std::mutex> lock(watchdog_->mu_);
  watchdog_->entries_.erase(id_);
}

void IdleWatchdog::Watch::Touch() {
  std::lock_guard<std::mutex> lock(watchdog_->mu_);
  watchdog_->entries_[id_].last_activity = absl::Now();
}

bool IdleWatchdog::Watch::fired() const {
  std::lock_guard<std::mutex> lock(watchdog_->mu_);
  auto it = watchdog_->entries_.find(id_);
  return it != watchdog_->entries_.end() && it->second.fired;
}

IdleWatchdog::IdleWatchdog(absl::Duration timeout)
    : timeout_(timeout), thread_([this] { Run(); }) {}

IdleWatchdog::~IdleWatchdog() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  stop_cv_.notify_all();
  thread_.join();
}

std::unique_ptr<IdleWatchdog::Watch> IdleWatchdog::Start(std::function<void()> on_idle) {
  std::lock_guard<std::mutex> lock(mu_);
  const uint64_t id = next_id_++;
  entries_[id] = Entry{absl::Now(), std::move(on_idle), false};
  return std::unique_ptr<Watch>(new Watch(this, id));
}

void IdleWatchdog::Run() {
  // A few checks per timeout: a call ends between 1 and 1.25 timeouts after its last message.
  const absl::Duration period =
      std::clamp(timeout_ / 4, absl::Milliseconds(10), absl::Seconds(1));
  std::unique_lock<std::mutex> lock(mu_);
  while (!stop_) {
    stop_cv_.wait_for(lock, absl::ToChronoNanoseconds(period));
    const absl::Time now = absl::Now();
    for (auto& [id, entry] : entries_) {
      if (entry.fired || now - entry.last_activity < timeout_) continue;
      entry.fired = true;
      // Under the lock: the Watch (and the call it watches) cannot go away meanwhile.
      entry.on_idle();
    }
  }
}

}  // namespace calib::server
