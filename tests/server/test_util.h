// Shared by the tests of server/: per-test temporary directories, stores with sessions and
// jobs, rendered jig scans, upload headers, simulated measured captures and the outcomes of
// the server's uploads.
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
#include "calib/storage/store.h"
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

  // Starts another calibd with `config` but its own data directory (TempPath("data2")),
  // which must fail UNAVAILABLE (a port the running calibd holds): its message. Another
  // code fails the test; a start fails it and gives "".
  std::string UnavailableStartMessage(ServerConfig config) const;

 private:
  ::calib::testing::TempDir dir_{"calib-server-test"};
};

// Starts an in-process calibd with `config` and `hooks` into `*server`, and an insecure
// channel to it into `*channel`. CalibServer::Start's status when it cannot.
absl::Status StartLocalServer(const ServerConfig& config, const ServerHooks& hooks,
                              std::unique_ptr<CalibServer>* server,
                              std::shared_ptr<grpc::Channel>* channel);

// The store at `path` (":memory:": SQLite in memory); nullptr and a failed test when it
// does not open.
std::unique_ptr<storage::Store> OpenStore(const std::string& path);

// Creates a session of an rb5-850 (6 joints, the 50 mm jig of JigScan) named `name` in
// `store`: its id; "" and a failed test when the store refuses.
std::string CreateRb5Session(storage::Store& store, const std::string& name = "");

// Creates `job` (its session_id set) in `store`: its id; "" and a failed test when the
// store refuses.
std::string CreateJob(storage::Store& store, const storage::JobRecord& job);

// The first message of an UploadCapture stream: the header of pose `pose` of session
// `session_id` with `joints` joint angles (0, 10, 20, ... degrees) and `points` points as
// packed little-endian float32 xyz.
calib::v1::UploadCaptureRequest UploadHeader(const std::string& session_id, int pose,
                                             int64_t points, int joints = 6);

// Adds poses 0 .. poses - 1 of a simulated cell (calib::sim, the given seed, otherwise
// the defaults) to session `session_id` through AddMeasuredCapture: their joints and
// measured apexes. A cell that cannot be simulated or a refused capture fails the test.
void AddSimulatedMeasuredCaptures(calib::v1::CaptureService::Stub& captures,
                                  const std::string& session_id, int poses, uint64_t seed);

// The number of captures ListCaptures returns for `session_id` on its first page (a
// failed call fails the test and counts 0).
// The same poses written straight into `store` as measured captures of `session_id` (no
// server): for the tests of the runner and of the gRPC-free cores.
void StoreSimulatedMeasuredCaptures(storage::Store& store, const std::string& session_id, int poses,
                                    uint64_t seed);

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
