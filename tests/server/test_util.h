// Shared by the tests of server/: a per-test temporary directory and rendered jig scans.
#ifndef CALIB_TESTS_SERVER_TEST_UTIL_H_
#define CALIB_TESTS_SERVER_TEST_UTIL_H_

#include <cstdint>
#include <string>

#include "Eigen/Core"

namespace calib::server::testutil {

// A fresh directory under the system temp dir, named after the running test, removed
// with everything in it when the object goes.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  // A fresh subdirectory name under path() (not created).
  std::string Sub(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// A rendered scan of a 50 mm jig facing the scanner (calib::sim), as packed float32 bytes,
// with the simulator's true apex. `with_jig` false: only a background wall (no jig).
struct Scan {
  std::string bytes;
  int64_t points = 0;
  Eigen::Vector3d true_apex_mm;
};
Scan JigScan(const Eigen::Vector3d& apex_mm, unsigned seed, bool with_jig = true);

}  // namespace calib::server::testutil

#endif  // CALIB_TESTS_SERVER_TEST_UTIL_H_
