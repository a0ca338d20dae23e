// Shared by the tests of server/: per-test temporary directories and rendered jig scans.
#ifndef CALIB_TESTS_SERVER_TEST_UTIL_H_
#define CALIB_TESTS_SERVER_TEST_UTIL_H_

#include <cstdint>
#include <string>

#include "Eigen/Core"
#include "gtest/gtest.h"

namespace calib::server::testutil {

// A fixture whose tests each get a fresh directory under the system temp dir, named after
// the test, removed with everything in it after the test.
class TestWithTempDir : public ::testing::Test {
 protected:
  TestWithTempDir();
  ~TestWithTempDir() override;
  // `name` inside the test's directory (not created).
  std::string TempPath(const std::string& name) const { return dir_ + "/" + name; }

 private:
  std::string dir_;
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
