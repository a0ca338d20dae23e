// Memory figures of a process from /proc/PID/status, for the benchmark programs that start
// calibd (upload_bench, load_bench).
#ifndef CALIB_BENCH_PROC_MEMORY_H_
#define CALIB_BENCH_PROC_MEMORY_H_

#include <sys/types.h>

#include <fstream>
#include <string>

namespace calib::bench {

// The value of `field` ("VmHWM", "VmRSS") in /proc/PID/status, in MB (1e6 bytes); -1 when
// it cannot be read.
inline double ProcStatusMb(pid_t pid, const std::string& field) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(field + ":", 0) != 0) continue;
    return std::stod(line.substr(field.size() + 1)) * 1024 / 1e6;  // the kernel says kB
  }
  return -1;
}

}  // namespace calib::bench

#endif  // CALIB_BENCH_PROC_MEMORY_H_
