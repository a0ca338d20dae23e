#include "process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <thread>

#include "absl/strings/str_cat.h"

extern char** environ;

namespace calib::testing {
namespace {

std::vector<char*> Argv(std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  return argv;
}

int ExitCode(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return -WTERMSIG(status);
  return -1;
}

int WaitExit(pid_t pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return ExitCode(status);
}

// Waits up to `timeout` for child `pid` to exit: its exit code (as ExitCode), or nullopt
// when it is still running. Notified by the kernel (poll on a pidfd), no sleeping loop;
// kernels without pidfd_open fall back to polling waitpid every 5 ms.
std::optional<int> WaitExitFor(pid_t pid, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  const int pidfd = static_cast<int>(syscall(SYS_pidfd_open, pid, 0));
  int status = 0;
  while (true) {
    const pid_t w = waitpid(pid, &status, WNOHANG);
    if (w == pid || (w < 0 && errno != EINTR)) break;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      if (pidfd >= 0) close(pidfd);
      return std::nullopt;
    }
    if (pidfd >= 0) {
      pollfd p{pidfd, POLLIN, 0};
      (void)poll(&p, 1, static_cast<int>(left.count()));  // readable when the child exits
    } else {
      std::this_thread::sleep_for(std::min(left, std::chrono::milliseconds(5)));
    }
  }
  if (pidfd >= 0) close(pidfd);
  return ExitCode(status);
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

CalibdProcess::~CalibdProcess() {
  if (pid_ > 0) Kill9();
  if (stdout_fd_ >= 0) close(stdout_fd_);
}

absl::Status CalibdProcess::Start(const std::string& binary, const std::string& data_dir,
                                  const std::vector<std::string>& extra_args) {
  if (pid_ > 0) return absl::FailedPreconditionError("calibd already running");
  int pipe_fds[2];
  if (pipe(pipe_fds) != 0) return absl::InternalError("pipe failed");
  log_path_ = data_dir + ".calibd.log";
  std::vector<std::string> args = {binary,      "--data-dir", data_dir, "--bind",
                                   "127.0.0.1", "--port",     "0"};
  if (std::find(extra_args.begin(), extra_args.end(), "--log-level") == extra_args.end()) {
    args.insert(args.end(), {"--log-level", "info"});
  }
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  std::vector<char*> argv = Argv(args);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, pipe_fds[0]);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log_path_.c_str(),
                                   O_WRONLY | O_CREAT | O_APPEND, 0644);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, binary.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(pipe_fds[1]);
  if (rc != 0) {
    close(pipe_fds[0]);
    return absl::InternalError(absl::StrCat("cannot start ", binary, ": ", std::strerror(rc)));
  }
  pid_ = pid;
  stdout_fd_ = pipe_fds[0];
  // Read stdout until the listening line.
  std::string out;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  const std::string marker = "calibd listening on ";
  while (std::chrono::steady_clock::now() < deadline) {
    pollfd p{stdout_fd_, POLLIN, 0};
    if (poll(&p, 1, 100) > 0) {
      char buf[512];
      const ssize_t n = read(stdout_fd_, buf, sizeof(buf));
      if (n <= 0) break;  // calibd exited
      out.append(buf, static_cast<std::size_t>(n));
      const auto at = out.find(marker);
      const auto eol = at == std::string::npos ? std::string::npos : out.find('\n', at);
      if (eol != std::string::npos) {
        address_ = out.substr(at + marker.size(), eol - at - marker.size());
        // calibd may print "0.0.0.0:port" / "[::]:port": talk to loopback.
        const auto colon = address_.rfind(':');
        address_ = "127.0.0.1" + address_.substr(colon);
        return absl::OkStatus();
      }
    }
  }
  Kill9();
  return absl::InternalError(absl::StrCat("calibd did not report its address; stdout: '", out,
                                          "'; log:\n", Slurp(log_path_)));
}

absl::StatusOr<int> CalibdProcess::Stop(std::chrono::seconds timeout) {
  if (pid_ <= 0) return absl::FailedPreconditionError("calibd not running");
  kill(pid_, SIGTERM);
  const std::optional<int> code = WaitExitFor(pid_, timeout);
  if (!code.has_value()) {
    Kill9();
    return absl::DeadlineExceededError(
        absl::StrCat("calibd did not exit within ", timeout.count(), " s of SIGTERM (killed)"));
  }
  pid_ = -1;
  return *code;
}

void CalibdProcess::Kill9() {
  if (pid_ <= 0) return;
  kill(pid_, SIGKILL);
  WaitExit(pid_);
  pid_ = -1;
}

std::string CalibdProcess::ReadLog() const { return Slurp(log_path_); }

void CalibdProcess::Signal(int sig) {
  if (pid_ > 0) kill(pid_, sig);
}

bool CalibdProcess::WaitForLog(const std::string& text, int count,
                               std::chrono::milliseconds timeout) const {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (true) {
    const std::string log = Slurp(log_path_);
    int found = 0;
    for (std::size_t at = log.find(text); at != std::string::npos; at = log.find(text, at + 1)) {
      ++found;
    }
    if (found >= count) return true;
    if (std::chrono::steady_clock::now() >= end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

RunResult RunProcess(const std::string& binary, const std::vector<std::string>& args_in,
                     const std::map<std::string, std::string>& env, double timeout_s) {
  RunResult result;
  TempDir tmp;
  const std::string out_path = tmp.path() + "/out", err_path = tmp.path() + "/err";
  std::vector<std::string> args = {binary};
  args.insert(args.end(), args_in.begin(), args_in.end());
  std::vector<char*> argv = Argv(args);
  std::vector<std::string> env_strings;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string kv(*e);
    const std::string key = kv.substr(0, kv.find('='));
    if (env.count(key) == 0) env_strings.push_back(kv);
  }
  for (const auto& [k, v] : env) env_strings.push_back(k + "=" + v);
  std::vector<char*> envp = Argv(env_strings);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, binary.c_str(), &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    result.err = absl::StrCat("cannot start ", binary, ": ", std::strerror(rc));
    return result;
  }
  std::optional<int> code =
      WaitExitFor(pid, std::chrono::milliseconds(static_cast<int>(timeout_s * 1e3)));
  if (!code.has_value()) {
    kill(pid, SIGKILL);
    code = WaitExit(pid);
  }
  result.exit_code = *code;
  result.out = Slurp(out_path);
  result.err = Slurp(err_path);
  return result;
}

}  // namespace calib::testing
