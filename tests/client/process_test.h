// What the process-level tests of tests/client/ (calibd and calibctl run as subprocesses)
// share: the names of process.h they use unqualified, and the paths of the binaries under
// test, which each test target passes as compile definitions (tests/client/CMakeLists.txt).
// For test sources only: it declares names in namespace calib.
#ifndef CALIB_TESTS_CLIENT_PROCESS_TEST_H_
#define CALIB_TESTS_CLIENT_PROCESS_TEST_H_

#include <string>

#include "process.h"  // IWYU pragma: export

namespace calib {

using testing::CalibdProcess;
using testing::RunProcess;
using testing::RunResult;
using testing::TempDir;

#ifdef CALIBD_PATH
inline const std::string kCalibd = CALIBD_PATH;
#endif
#ifdef CALIBCTL_PATH
inline const std::string kCalibctl = CALIBCTL_PATH;
#endif
#ifdef CELL_CONTROLLER_PATH
inline const std::string kCellController = CELL_CONTROLLER_PATH;
#endif

}  // namespace calib

#endif  // CALIB_TESTS_CLIENT_PROCESS_TEST_H_
