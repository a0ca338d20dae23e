// A test fixture with its own calibd (one job worker, a fresh data directory) and a
// calib::client::Client connected to it (60 s per call); Calibctl runs calibctl against that
// server. The calibd log is printed when a test fails. For targets that link calib::client and
// define CALIBD_PATH and CALIBCTL_PATH (tests/client/CMakeLists.txt).
#ifndef CALIB_TESTS_CLIENT_CALIBD_CLIENT_TEST_H_
#define CALIB_TESTS_CLIENT_CALIBD_CLIENT_TEST_H_

#include <gtest/gtest.h>

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "calib/client/client.h"
#include "process_test.h"

namespace calib {

class CalibdClientTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const absl::Status started = server_.Start(kCalibd, root_.path() + "/data", {"--workers", "1"});
    ASSERT_TRUE(started.ok()) << started;
    client::ConnectionOptions options;
    options.call_timeout = absl::Seconds(60);
    absl::StatusOr<client::Client> c = client::Client::Connect(server_.address(), options);
    ASSERT_TRUE(c.ok()) << c.status();
    client_ = std::make_unique<client::Client>(*c);
  }
  void TearDown() override {
    if (HasFailure()) std::cerr << "---- calibd log ----\n" << server_.ReadLog() << "\n";
  }

  // calibctl --server <this calibd> --quiet ARGS, at most 120 s.
  RunResult Calibctl(std::vector<std::string> args) {
    args.insert(args.begin(), {"--server", server_.address(), "--quiet"});
    return RunProcess(kCalibctl, args, {}, 120);
  }

  TempDir root_;
  CalibdProcess server_;
  std::unique_ptr<client::Client> client_;
};

}  // namespace calib

#endif  // CALIB_TESTS_CLIENT_CALIBD_CLIENT_TEST_H_
