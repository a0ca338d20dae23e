#include "test_util.h"

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "calib/base/sync.h"
#include "calib/feature/jig.h"
#include "calib/sim/scanner.h"
#include "gtest/gtest.h"

namespace calib::server::testutil {

ServerConfig TestWithTempDir::LocalServerConfig() const {
  ServerConfig config;
  config.port = 0;
  config.bind = "127.0.0.1";
  config.data_dir = TempPath("data");
  config.workers = 1;
  config.drain_seconds = 0;
  return config;
}

absl::Status StartLocalServer(const ServerConfig& config, const ServerHooks& hooks,
                              std::unique_ptr<CalibServer>* server,
                              std::shared_ptr<grpc::Channel>* channel) {
  absl::StatusOr<std::unique_ptr<CalibServer>> started = CalibServer::Start(config, hooks);
  if (!started.ok()) return started.status();
  *server = *std::move(started);
  *channel = grpc::CreateChannel((*server)->address(), grpc::InsecureChannelCredentials());
  return absl::OkStatus();
}

int CaptureCount(calib::v1::CaptureService::Stub& captures, const std::string& session_id) {
  grpc::ClientContext ctx;
  calib::v1::ListCapturesRequest req;
  req.set_session_id(session_id);
  calib::v1::ListCapturesResponse resp;
  EXPECT_TRUE(captures.ListCaptures(&ctx, req, &resp).ok());
  return resp.captures_size();
}

Scan JigScan(const Eigen::Vector3d& apex_mm, unsigned seed, bool with_jig) {
  feature::CubeCornerJig jig;
  jig.leg_length_mm = 50;
  sim::ScanOptions o;
  o.target_points = 20000;
  o.noise_sigma_mm = 0.02;
  o.seed = seed;
  if (!with_jig) o.hidden_faces_mask = 0b111;
  o.background_wall = !with_jig;
  o.background_z_mm = apex_mm.z() + 100;
  o.background_half_size_mm = 60;
  const feature::JigPose pose = sim::FacingPose(apex_mm, 10, 20, seed);
  absl::StatusOr<sim::RenderedScan> r = sim::RenderScan(jig, {pose}, o);
  EXPECT_TRUE(r.ok()) << r.status();
  Scan s;
  if (!r.ok()) return s;
  s.points = static_cast<int64_t>(r->cloud.size());
  s.bytes.assign(reinterpret_cast<const char*>(r->cloud.points.data()),
                 static_cast<size_t>(s.points) * 12);
  s.true_apex_mm = pose.apex_mm;
  return s;
}

void UploadOutcomes::Add(const absl::Status& status) {
  std::lock_guard<std::mutex> lock(mu_);
  statuses_.push_back(status);
  added_.notify_all();
}

absl::Status UploadOutcomes::WaitFor(size_t n, absl::Duration timeout) {
  std::unique_lock<std::mutex> lock(mu_);
  const absl::Time deadline = absl::Now() + timeout;
  while (statuses_.size() < n) {
    if (base::WaitUntil(added_, lock, deadline) && statuses_.size() < n) {
      return absl::DeadlineExceededError(absl::StrCat("the server finished ", statuses_.size(),
                                                      " uploads, not ", n, ", within ",
                                                      absl::FormatDuration(timeout)));
    }
  }
  return statuses_[n - 1];
}

}  // namespace calib::server::testutil
