// Tests of calib/base/sync.h: a notification seen across threads, timeouts that expire,
// and WaitUntil's deadline contract.
#include "calib/base/sync.h"

#include <gtest/gtest.h>

#include <condition_variable>
#include <mutex>
#include <thread>

#include "absl/time/clock.h"
#include "absl/time/time.h"

namespace calib::base {
namespace {

TEST(Notification, WakesAWaiterOnAnotherThreadAndPublishesWrites) {
  Notification ready;
  int value = 0;  // written before Notify, read after the wait: ordered by the notification
  std::thread producer([&] {
    value = 42;
    ready.Notify();
  });
  ready.WaitForNotification();
  EXPECT_TRUE(ready.HasBeenNotified());
  EXPECT_EQ(value, 42);
  producer.join();
  // Already notified: returns at once, whatever the timeout.
  EXPECT_TRUE(ready.WaitForNotificationWithTimeout(absl::ZeroDuration()));
}

TEST(Notification, TimesOutWhenNeverNotified) {
  Notification never;
  EXPECT_FALSE(never.HasBeenNotified());
  const absl::Time t0 = absl::Now();
  EXPECT_FALSE(never.WaitForNotificationWithTimeout(absl::Milliseconds(20)));
  EXPECT_GE(absl::Now() - t0, absl::Milliseconds(20));
  EXPECT_FALSE(never.WaitForNotificationWithTimeout(-absl::Seconds(1)));
}

TEST(WaitUntil, TrueOnlyOnceTheDeadlineHasPassed) {
  std::mutex mu;
  std::condition_variable cv;
  std::unique_lock<std::mutex> lock(mu);
  EXPECT_TRUE(WaitUntil(cv, lock, absl::Now() - absl::Seconds(1)));
  const absl::Time deadline = absl::Now() + absl::Milliseconds(20);
  while (!WaitUntil(cv, lock, deadline)) {
  }
  EXPECT_GE(absl::Now(), deadline);
  EXPECT_TRUE(lock.owns_lock());
}

}  // namespace
}  // namespace calib::base
