// Test helpers: run calibd and calibctl as separate processes.
#ifndef CALIB_TESTS_CLIENT_PROCESS_H_
#define CALIB_TESTS_CLIENT_PROCESS_H_

#include <sys/types.h>

#include <chrono>
#include <map>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "support/temp_dir.h"  // IWYU pragma: export (TempDir)

namespace calib::testing {

// calibd as a child process on 127.0.0.1 and a free port (--port 0: the port is read
// from calibd's "calibd listening on ADDR" line). Its stderr goes to `log_path()`.
class CalibdProcess {
 public:
  CalibdProcess() = default;
  ~CalibdProcess();  // SIGKILL if still running
  CalibdProcess(const CalibdProcess&) = delete;
  CalibdProcess& operator=(const CalibdProcess&) = delete;

  // Starts `binary` with --data-dir data_dir --bind 127.0.0.1 --port 0 and `extra_args`,
  // and waits (up to 30 s) for the listening line.
  absl::Status Start(const std::string& binary, const std::string& data_dir,
                     const std::vector<std::string>& extra_args = {});
  // SIGTERM and wait up to `timeout`; returns the exit code (or -signal).
  // DEADLINE_EXCEEDED (after a SIGKILL) when calibd does not exit in time.
  absl::StatusOr<int> Stop(std::chrono::seconds timeout = std::chrono::seconds(60));
  // SIGKILL and wait.
  void Kill9();
  // Sends `sig` (e.g. SIGHUP) without waiting.
  void Signal(int sig);
  // Waits until the log holds `text` `count` times (checking every 20 ms, at most
  // `timeout`); false when it does not.
  bool WaitForLog(const std::string& text, int count = 1,
                  std::chrono::milliseconds timeout = std::chrono::seconds(30)) const;
  bool running() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }
  const std::string& address() const { return address_; }
  const std::string& log_path() const { return log_path_; }
  std::string ReadLog() const;

 private:
  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  std::string address_;
  std::string log_path_;
};

struct RunResult {
  int exit_code = -1;  // -signal when killed by a signal
  std::string out;
  std::string err;
};

// Runs `binary args...` to completion with extra environment variables; captures stdout
// and stderr. Kills it (SIGKILL: exit_code -9) after `timeout_s`.
RunResult RunProcess(const std::string& binary, const std::vector<std::string>& args,
                     const std::map<std::string, std::string>& env = {}, double timeout_s = 120);

}  // namespace calib::testing

#endif  // CALIB_TESTS_CLIENT_PROCESS_H_
