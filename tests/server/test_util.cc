#include "test_util.h"

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "calib/base/sync.h"
#include "calib/feature/jig.h"
#include "calib/sim/cell.h"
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

std::string TestWithTempDir::UnavailableStartMessage(ServerConfig config) const {
  config.data_dir = TempPath("data2");
  absl::StatusOr<std::unique_ptr<CalibServer>> server = CalibServer::Start(config);
  EXPECT_FALSE(server.ok()) << "a second calibd started";
  if (server.ok()) return "";
  EXPECT_EQ(server.status().code(), absl::StatusCode::kUnavailable) << server.status();
  return std::string(server.status().message());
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

std::unique_ptr<storage::Store> OpenStore(const std::string& path) {
  absl::StatusOr<std::unique_ptr<storage::Store>> store = storage::Store::Open(path);
  EXPECT_TRUE(store.ok()) << path << ": " << store.status();
  return store.ok() ? *std::move(store) : nullptr;
}

std::string CreateRb5Session(storage::Store& store, const std::string& name) {
  storage::SessionRecord s;
  s.display_name = name;
  s.robot_model = "rb5-850";
  s.joint_count = 6;
  s.jig_leg_length_mm = 50;
  absl::StatusOr<storage::SessionRecord> created = store.CreateSession(s);
  EXPECT_TRUE(created.ok()) << created.status();
  return created.ok() ? created->session_id : "";
}

std::string CreateJob(storage::Store& store, const storage::JobRecord& job) {
  absl::StatusOr<storage::JobRecord> created = store.CreateJob(job);
  EXPECT_TRUE(created.ok()) << created.status();
  return created.ok() ? created->job_id : "";
}

calib::v1::UploadCaptureRequest UploadHeader(const std::string& session_id, int pose,
                                             int64_t points, int joints) {
  calib::v1::UploadCaptureRequest msg;
  calib::v1::UploadCaptureHeader* h = msg.mutable_header();
  h->set_session_id(session_id);
  h->set_pose_id(pose);
  for (int j = 0; j < joints; ++j) h->add_joints_deg(10.0 * j);
  h->set_point_format(calib::v1::POINT_FORMAT_XYZ_F32_LE);
  h->set_point_count(points);
  return msg;
}

namespace {

// The cell of the two functions below: `poses` poses, seed `seed`, otherwise the defaults.
absl::StatusOr<sim::VirtualCell> SimulatedCell(int poses, uint64_t seed) {
  sim::CellOptions options;
  options.num_poses = poses;
  options.seed = seed;
  return sim::SimulateCell(options);
}

}  // namespace

void AddSimulatedMeasuredCaptures(calib::v1::CaptureService::Stub& captures,
                                  const std::string& session_id, int poses, uint64_t seed) {
  const absl::StatusOr<sim::VirtualCell> cell = SimulatedCell(poses, seed);
  ASSERT_TRUE(cell.ok()) << cell.status();
  for (int i = 0; i < poses; ++i) {
    calib::v1::AddMeasuredCaptureRequest add;
    add.set_session_id(session_id);
    add.set_pose_id(i);
    const sim::CellPose& p = cell->poses[static_cast<size_t>(i)];
    add.mutable_joints_deg()->Add(p.joints_deg.begin(), p.joints_deg.end());
    add.mutable_apex_mm()->set_x(p.measured_apex_mm.x());
    add.mutable_apex_mm()->set_y(p.measured_apex_mm.y());
    add.mutable_apex_mm()->set_z(p.measured_apex_mm.z());
    grpc::ClientContext ctx;
    calib::v1::Capture capture;
    EXPECT_TRUE(captures.AddMeasuredCapture(&ctx, add, &capture).ok());
  }
}

void StoreSimulatedMeasuredCaptures(storage::Store& store, const std::string& session_id, int poses,
                                    uint64_t seed) {
  const absl::StatusOr<sim::VirtualCell> cell = SimulatedCell(poses, seed);
  ASSERT_TRUE(cell.ok()) << cell.status();
  for (int i = 0; i < poses; ++i) {
    const sim::CellPose& p = cell->poses[static_cast<size_t>(i)];
    storage::CaptureRecord c;
    c.session_id = session_id;
    c.pose_id = i;
    c.joints_deg = p.joints_deg;
    c.source = storage::CaptureSource::kMeasured;
    for (int k = 0; k < 3; ++k) c.apex_mm[k] = p.measured_apex_mm[k];
    ASSERT_TRUE(store.CreateCapture(c).ok());
  }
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
