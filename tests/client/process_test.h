// What the process-level tests of tests/client/ (calibd and calibctl run as subprocesses)
// share: the names of process.h they use unqualified, and the paths of the binaries under
// test, which each test target passes as compile definitions (tests/client/CMakeLists.txt),
// and what the tests do through those binaries more than once.
// For test sources only: it declares names in namespace calib.
#ifndef CALIB_TESTS_CLIENT_PROCESS_TEST_H_
#define CALIB_TESTS_CLIENT_PROCESS_TEST_H_

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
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
#ifdef CALIBCTL_PATH
// `calibctl simulate` of a dataset of `poses` poses (--density 1.5, --seed `seed`) into
// `dir`, then `calibctl upload` of it to `server` (--robot rb5-850, -j 2): the new
// session's id in *session. A failing command fails the test fatally (call it in
// ASSERT_NO_FATAL_FAILURE).
inline void SimulateAndUpload(const CalibdProcess& server, const std::string& dir, int poses,
                              int seed, std::string* session) {
  const auto calibctl = [&](std::vector<std::string> args) {
    args.insert(args.begin(), {"--server", server.address(), "--quiet"});
    return RunProcess(kCalibctl, args, {}, 180);
  };
  RunResult sim = calibctl({"simulate", dir, "--poses", absl::StrCat(poses), "--density", "1.5",
                            "--seed", absl::StrCat(seed)});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  RunResult up = calibctl({"upload", dir, "--robot", "rb5-850", "-j", "2"});
  ASSERT_EQ(up.exit_code, 0) << up.err;
  *session = std::string(absl::StripAsciiWhitespace(up.out));
}
#endif
#ifdef CELL_CONTROLLER_PATH
inline const std::string kCellController = CELL_CONTROLLER_PATH;
#endif

}  // namespace calib

#endif  // CALIB_TESTS_CLIENT_PROCESS_TEST_H_
