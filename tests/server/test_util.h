// Shared by the tests of server/: per-test temporary directories, rendered jig scans and
// the outcomes of the server's uploads.
#ifndef CALIB_TESTS_SERVER_TEST_UTIL_H_
#define CALIB_TESTS_SERVER_TEST_UTIL_H_

#include <grpcpp/grpcpp.h>

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/time/time.h"
#include "calib/v1/capture.grpc.pb.h"
#include "gtest/gtest.h"
#include "server/config.h"
#include "server/server.h"
#include "support/temp_dir.h"

namespace calib::server::testutil {

// A fixture whose tests each get a fresh directory under the system temp dir (mkdtemp),
// removed with everything in it after the test.
class TestWithTempDir : public ::testing::Test {
 protected:
  // `name` inside the test's directory (not created).
  std::string TempPath(const std::string& name) const { return dir_.File(name); }

  // The config of a test's calibd: a free port on 127.0.0.1, the store in
  // TempPath("data"), one worker, no drain on shutdown.
  ServerConfig LocalServerConfig() const;

 private:
  ::calib::testing::TempDir dir_{"calib-server-test"};
};

// Starts an in-process calibd with `config` and `hooks` into `*server`, and an insecure
// channel to it into `*channel`. CalibServer::Start's status when it cannot.
absl::Status StartLocalServer(const ServerConfig& config, const ServerHooks& hooks,
                              std::unique_ptr<CalibServer>* server,
                              std::shared_ptr<grpc::Channel>* channel);

// The number of captures ListCaptures returns for `session_id` on its first page (a
// failed call fails the test and counts 0).
int CaptureCount(calib::v1::CaptureService::Stub& captures, const std::string& session_id);

// A rendered scan of a 50 mm jig facing the scanner (calib::sim), as packed float32 bytes,
// with the simulator's true apex. `with_jig` false: only a background wall (no jig).
struct Scan {
  std::string bytes;
  int64_t points = 0;
  Eigen::Vector3d true_apex_mm;
};
Scan JigScan(const Eigen::Vector3d& apex_mm, unsigned seed, bool with_jig = true);

// Collects the outcomes of the server's UploadCapture calls (a ServerHooks callback calls
// Add), in order, so that a test can wait until the server is done with an upload instead
// of sleeping. Thread-safe.
class UploadOutcomes {
 public:
  void Add(const absl::Status& status);
  // The n-th outcome (1-based), or DeadlineExceeded when fewer than n came within `timeout`.
  absl::Status WaitFor(size_t n, absl::Duration timeout);

 private:
  std::mutex mu_;  // std, not absl: seen by TSan (calib/base/sync.h)
  std::condition_variable added_;
  std::vector<absl::Status> statuses_ ABSL_GUARDED_BY(mu_);
};

}  // namespace calib::server::testutil

#endif  // CALIB_TESTS_SERVER_TEST_UTIL_H_
