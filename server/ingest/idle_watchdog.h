// IdleWatchdog: ends streams that stop sending (ServerConfig::upload_idle_timeout_seconds).
// A call registers with Start(on_idle) and calls Touch() whenever a message arrives; one
// thread checks every registered call a few times per timeout and runs on_idle once for a
// call that has been silent for the whole timeout (for an upload: cancel the gRPC call with
// DEADLINE_EXCEEDED, which wakes its blocked Read). Without gRPC: tests drive it directly.
#ifndef CALIB_SERVER_INGEST_IDLE_WATCHDOG_H_
#define CALIB_SERVER_INGEST_IDLE_WATCHDOG_H_

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include "absl/base/thread_annotations.h"
#include "absl/time/time.h"

namespace calib::server {

class IdleWatchdog {
 public:
  // One watched call; destroying it unregisters the call (after that on_idle never runs,
  // and it is not running: a running on_idle finishes before the destructor returns).
  class Watch {
   public:
    ~Watch();
    Watch(const Watch&) = delete;
    Watch& operator=(const Watch&) = delete;
    // Something arrived: the idle time starts again.
    void Touch();
    // True once on_idle has run (the call was ended for silence).
    bool fired() const;

   private:
    friend class IdleWatchdog;
    Watch(IdleWatchdog* watchdog, uint64_t id) : watchdog_(watchdog), id_(id) {}
    IdleWatchdog* watchdog_;
    uint64_t id_;
  };

  // Starts the checking thread. `timeout` > 0.
  explicit IdleWatchdog(absl::Duration timeout);
  ~IdleWatchdog();  // stops the thread; every Watch must be gone by then
  IdleWatchdog(const IdleWatchdog&) = delete;
  IdleWatchdog& operator=(const IdleWatchdog&) = delete;

  // Watches a call from now; `on_idle` runs on the watchdog's thread, at most once.
  std::unique_ptr<Watch> Start(std::function<void()> on_idle);

  absl::Duration timeout() const { return timeout_; }

 private:
  struct Entry {
    absl::Time last_activity;
    std::function<void()> on_idle;
    bool fired = false;
  };
  void Run();

  const absl::Duration timeout_;
  mutable std::mutex mu_;  // std, not absl: seen by TSan (calib/base/sync.h)
  std::condition_variable stop_cv_;
  bool stop_ ABSL_GUARDED_BY(mu_) = false;
  uint64_t next_id_ ABSL_GUARDED_BY(mu_) = 0;
  std::map<uint64_t, Entry> entries_ ABSL_GUARDED_BY(mu_);
  std::thread thread_;  // last: starts after the members above exist
};

}  // namespace calib::server

#endif  // CALIB_SERVER_INGEST_IDLE_WATCHDOG_H_
