// Synchronisation that ThreadSanitizer can see, with absl time. Debian's libabsl is not
// built with TSan, so absl::Mutex, absl::CondVar and absl::Notification are invisible to
// it and every access they protect is reported as a race; std::mutex and
// std::condition_variable are pthread-based, which TSan intercepts. Project code
// synchronises with those (see docs/engineering.md, "Sanitizers"), with these two
// helpers where it used absl's deadline waits and notifications, and marks the hand-offs
// that an uninstrumented library orders (HappensBefore / HappensAfter, below).
#ifndef CALIB_BASE_SYNC_H_
#define CALIB_BASE_SYNC_H_

#include <algorithm>
#include <condition_variable>
#include <mutex>

#include "absl/time/clock.h"
#include "absl/time/time.h"

namespace calib::base {

// Waits on `cv` (with `lock` held, as std::condition_variable::wait) until it is notified,
// wakes spuriously, or `deadline` passes. True when the deadline has passed (the contract
// of absl::CondVar::WaitWithDeadline), so callers loop on their condition:
//   while (!ready && !WaitUntil(cv, lock, deadline)) {}
// absl::InfiniteFuture() waits until notified.
inline bool WaitUntil(std::condition_variable& cv, std::unique_lock<std::mutex>& lock,
                      absl::Time deadline) {
  const absl::Duration left = deadline - absl::Now();
  if (left <= absl::ZeroDuration()) return true;
  // A bounded wait each time (chrono durations overflow near infinity); callers loop.
  cv.wait_for(lock, absl::ToChronoNanoseconds(std::min(left, absl::Hours(1))));
  return absl::Now() >= deadline;
}

// An event that happens once (absl::Notification's interface, on std primitives):
// Notify() once from any thread; any number of threads wait for it.
class Notification {
 public:
  Notification() = default;
  Notification(const Notification&) = delete;
  Notification& operator=(const Notification&) = delete;

  // Marks the event as happened and wakes every waiter. Must be called at most once.
  void Notify() {
    std::lock_guard<std::mutex> lock(mu_);
    notified_ = true;
    cv_.notify_all();
  }
  bool HasBeenNotified() const {
    std::lock_guard<std::mutex> lock(mu_);
    return notified_;
  }
  void WaitForNotification() const {
    (void)WaitForNotificationWithTimeout(absl::InfiniteDuration());
  }
  // True when notified within `timeout`, false when it timed out first.
  bool WaitForNotificationWithTimeout(absl::Duration timeout) const {
    const absl::Time deadline = absl::Now() + timeout;
    std::unique_lock<std::mutex> lock(mu_);
    while (!notified_) {
      if (WaitUntil(cv_, lock, deadline)) return notified_;
    }
    return true;
  }

 private:
  mutable std::mutex mu_;
  mutable std::condition_variable cv_;
  bool notified_ = false;
};

// A hand-off that TSan cannot see: libraries not built with TSan (Debian's gRPC) order
// some of our work on their own locks, e.g. gRPC runs the hook points of one call's
// interceptor one after another, each maybe on another thread. The thread that is done
// with an object calls HappensBefore(obj) before handing it on; the thread that takes it
// calls HappensAfter(obj) before touching it. TSan then orders the two (ThreadSanitizer's
// __tsan_release / __tsan_acquire); in other builds both are no-ops. Use them only where the
// library documents the ordering: they tell TSan to trust it.
#if defined(__SANITIZE_THREAD__)
#define CALIB_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define CALIB_TSAN 1
#endif
#endif
#if defined(CALIB_TSAN)
extern "C" void __tsan_acquire(void* addr);
extern "C" void __tsan_release(void* addr);
inline void HappensBefore(const void* obj) { __tsan_release(const_cast<void*>(obj)); }
inline void HappensAfter(const void* obj) { __tsan_acquire(const_cast<void*>(obj)); }
#else
inline void HappensBefore(const void*) {}
inline void HappensAfter(const void*) {}
#endif

}  // namespace calib::base

#endif  // CALIB_BASE_SYNC_H_
