// In-process tests of calibd: a CalibServer on a loopback port with a temporary data
// directory, driven through the generated calib.v1 stubs.
#include "server/server.h"

#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "calib/base/grpc_status.h"
#include "calib/base/random.h"
#include "calib/base/sync.h"
#include "calib/calibration/calibrate.h"
#include "calib/feature/jig.h"
#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/model_file.h"
#include "calib/kinematics/presets.h"
#include "calib/sim/scanner.h"
#include "calib/storage/store.h"
#include "calib/v1/capture.grpc.pb.h"
#include "calib/v1/job.grpc.pb.h"
#include "calib/v1/robot.grpc.pb.h"
#include "calib/v1/session.grpc.pb.h"
#include "gmock/gmock.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "gtest/gtest.h"
#include "server/data_dir_lock.h"
#include "test_util.h"

namespace calib::server {
namespace {

using ::testing::HasSubstr;
using testutil::JigScan;
using testutil::Scan;
namespace v1 = ::calib::v1;

// Joint sets of the RB5-850 that keep the jig in front of the robot, and the apex each
// gives on the "true" arm (Table 3) plus noise: measured captures for calibration tests.
struct Pose {
  std::vector<double> joints_deg;
  Eigen::Vector3d apex_mm;
};

std::vector<Pose> TruePoses(int n, double noise_mm, unsigned seed) {
  const kinematics::RobotModel truth = kinematics::Rb5_850Table3();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> noise(0, noise_mm);
  // An arbitrary scanner frame: distances do not depend on it.
  Eigen::Isometry3d scanner_from_base = Eigen::Isometry3d::Identity();
  scanner_from_base.linear() =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, -1, 0.4).normalized()).toRotationMatrix();
  scanner_from_base.translation() = Eigen::Vector3d(-300, 120, 900);
  const double home[6] = {0, 0, 80, 105, -90, 0};
  std::vector<Pose> out;
  for (int i = 0; i < n; ++i) {
    Pose p;
    for (int j = 0; j < 6; ++j) p.joints_deg.push_back(home[j] + 30 * u(rng));
    const Eigen::Vector3d base = *kinematics::ToolPosition(truth, p.joints_deg);
    p.apex_mm = scanner_from_base * base + base::DrawVector3(noise, rng);
    out.push_back(p);
  }
  return out;
}

// How long a test waits for something the server does at once, before failing.
constexpr absl::Duration kPatience = absl::Seconds(30);

class ServerTest : public testutil::TestWithTempDir {
 protected:
  // CALIB_TEST_LOG=1 shows calibd's log (one line per RPC and job transition).
  static void SetUpTestSuite() {
    spdlog::set_level(std::getenv("CALIB_TEST_LOG") != nullptr ? spdlog::level::debug
                                                               : spdlog::level::off);
  }

  void SetUp() override {
    config_ = LocalServerConfig();
    config_.max_sessions = 20;
    config_.max_scan_points = 200'000;
    StartServer();
  }

  void TearDown() override {
    if (!release_job_.HasBeenNotified()) release_job_.Notify();  // never leave a worker waiting
    StopServer();
  }

  void StartServer() {
    const absl::Status started = testutil::StartLocalServer(config_, hooks_, &server_, &channel_);
    ASSERT_TRUE(started.ok()) << started;
    robots_ = v1::RobotService::NewStub(channel_);
    sessions_ = v1::SessionService::NewStub(channel_);
    captures_ = v1::CaptureService::NewStub(channel_);
    jobs_ = v1::CalibrationService::NewStub(channel_);
    health_ = grpc::health::v1::Health::NewStub(channel_);
  }

  void StopServer() {
    if (server_ != nullptr) server_->Shutdown(0);
    server_.reset();
  }

  std::string NewSession() {
    grpc::ClientContext ctx;
    v1::CreateSessionRequest req;
    req.set_robot_model("rb5-850");
    v1::Session s;
    grpc::Status st = sessions_->CreateSession(&ctx, req, &s);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return s.session_id();
  }

  using UploadWriter = std::unique_ptr<grpc::ClientWriter<v1::UploadCaptureRequest>>;

  // Opens an upload stream and sends `header` (unless `send_header` is false); the caller
  // sends the chunks (SendChunk) and finishes the call.
  UploadWriter StartUpload(grpc::ClientContext* ctx, v1::UploadCaptureResponse* resp,
                           const v1::UploadCaptureHeader& header, bool send_header = true) {
    UploadWriter writer = captures_->UploadCapture(ctx, resp);
    if (send_header) {
      v1::UploadCaptureRequest msg;
      *msg.mutable_header() = header;
      writer->Write(msg);
    }
    return writer;
  }

  // A new session and an upload of a jig scan (at z = 700 mm, JigScan `seed`) as pose
  // `pose`, open after its header: the test sends the chunks (SendChunk) and ends the call.
  struct OpenJigUpload {
    std::string sid;
    Scan scan;
    grpc::ClientContext ctx;
    v1::UploadCaptureResponse resp;
    UploadWriter writer;
  };
  std::unique_ptr<OpenJigUpload> StartJigUpload(int pose, unsigned seed) {
    auto upload = std::make_unique<OpenJigUpload>();
    upload->sid = NewSession();
    upload->scan = JigScan(Eigen::Vector3d(0, 0, 700), seed);
    upload->writer =
        StartUpload(&upload->ctx, &upload->resp, Header(upload->sid, pose, upload->scan.points));
    return upload;
  }

  static bool SendChunk(const UploadWriter& writer, const std::string& bytes) {
    v1::UploadCaptureRequest msg;
    msg.set_chunk(bytes);
    return writer->Write(msg);
  }

  // Streams one upload; `chunk_bytes` splits the payload (any size, may cut points).
  grpc::Status Upload(const v1::UploadCaptureHeader& header, const std::string& payload,
                      size_t chunk_bytes, v1::UploadCaptureResponse* resp,
                      bool send_header = true) {
    grpc::ClientContext ctx;
    UploadWriter writer = StartUpload(&ctx, resp, header, send_header);
    for (size_t off = 0; off < payload.size(); off += chunk_bytes) {
      if (!SendChunk(writer, payload.substr(off, chunk_bytes))) break;
    }
    writer->WritesDone();
    return writer->Finish();
  }

  v1::UploadCaptureHeader Header(const std::string& session, int pose, int64_t points,
                                 int joints = 6) {
    return testutil::UploadHeader(session, pose, points, joints).header();
  }

  grpc::Status Reprocess(const std::string& session, int pose, v1::Capture* out) {
    grpc::ClientContext ctx;
    v1::ReprocessCaptureRequest req;
    req.set_session_id(session);
    req.set_pose_id(pose);
    return captures_->ReprocessCapture(&ctx, req, out);
  }

  int CaptureCount(const std::string& session) {
    return testutil::CaptureCount(*captures_, session);
  }

  void AddMeasured(const std::string& session, const std::vector<Pose>& poses) {
    for (size_t i = 0; i < poses.size(); ++i) {
      grpc::ClientContext ctx;
      v1::AddMeasuredCaptureRequest req;
      req.set_session_id(session);
      req.set_pose_id(static_cast<int>(i));
      for (double q : poses[i].joints_deg) req.add_joints_deg(q);
      req.mutable_apex_mm()->set_x(poses[i].apex_mm.x());
      req.mutable_apex_mm()->set_y(poses[i].apex_mm.y());
      req.mutable_apex_mm()->set_z(poses[i].apex_mm.z());
      v1::Capture c;
      grpc::Status st = captures_->AddMeasuredCapture(&ctx, req, &c);
      ASSERT_TRUE(st.ok()) << st.error_message();
    }
  }

  grpc::Status Submit(const v1::SubmitCalibrationRequest& req, v1::Job* job) {
    grpc::ClientContext ctx;
    return jobs_->SubmitCalibration(&ctx, req, job);
  }

  // Watches until done, for at most `timeout`; returns the last message's job and the
  // messages seen.
  v1::Job WatchUntilDone(const std::string& job_id, int* messages = nullptr,
                         absl::Duration timeout = absl::Seconds(120)) {
    grpc::ClientContext ctx;
    ctx.set_deadline(absl::ToChronoTime(absl::Now() + timeout));
    v1::WatchJobRequest req;
    req.set_job_id(job_id);
    auto reader = jobs_->WatchJob(&ctx, req);
    v1::WatchJobResponse msg;
    v1::Job last;
    int n = 0;
    while (reader->Read(&msg)) {
      ++n;
      if (msg.done()) last = msg.job();
    }
    grpc::Status st = reader->Finish();
    EXPECT_TRUE(st.ok()) << "watching job " << job_id << " (at most "
                         << absl::FormatDuration(timeout) << "): " << st.error_message();
    if (messages != nullptr) *messages = n;
    return last;
  }

  grpc::health::v1::HealthCheckResponse::ServingStatus Health(const std::string& service) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(2));
    grpc::health::v1::HealthCheckRequest req;
    req.set_service(service);
    grpc::health::v1::HealthCheckResponse resp;
    grpc::Status st = health_->Check(&ctx, req, &resp);
    if (!st.ok()) return grpc::health::v1::HealthCheckResponse::UNKNOWN;
    return resp.status();
  }

  // Polls a call on a fresh channel until the server refuses it (it has stopped
  // listening), for at most `timeout`.
  bool NewCallsAreRefusedWithin(absl::Duration timeout) {
    const absl::Time deadline = absl::Now() + timeout;
    auto channel = grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials());
    auto stub = v1::RobotService::NewStub(channel);
    while (absl::Now() < deadline) {
      grpc::ClientContext ctx;
      ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(2));
      v1::ListRobotModelsResponse resp;
      if (!stub->ListRobotModels(&ctx, {}, &resp).ok()) return true;
      absl::SleepFor(absl::Milliseconds(5));
    }
    return false;
  }

  // One unary call with a fresh context; a call that fails fails the test.
  template <typename Stub, typename Request, typename Response>
  static Response CallOk(Stub& stub,
                         grpc::Status (Stub::*rpc)(grpc::ClientContext*, const Request&, Response*),
                         const Request& req) {
    grpc::ClientContext ctx;
    Response resp;
    const grpc::Status st = (stub.*rpc)(&ctx, req, &resp);
    EXPECT_TRUE(st.ok()) << req.GetTypeName() << " " << req.ShortDebugString() << ": "
                         << st.error_message();
    return resp;
  }
  v1::Job GetJob(const std::string& job_id) {
    v1::GetJobRequest req;
    req.set_job_id(job_id);
    return CallOk(*jobs_, &v1::CalibrationService::Stub::GetJob, req);
  }
  v1::Session GetSession(const std::string& session_id) {
    v1::GetSessionRequest req;
    req.set_session_id(session_id);
    return CallOk(*sessions_, &v1::SessionService::Stub::GetSession, req);
  }

  ServerConfig config_;
  ServerHooks hooks_;
  // For a test whose hook holds the worker inside a job: the hook notifies in_job_ and
  // waits for release_job_ (TearDown releases it before the server stops).
  base::Notification in_job_;
  base::Notification release_job_;
  std::unique_ptr<CalibServer> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::RobotService::Stub> robots_;
  std::unique_ptr<v1::SessionService::Stub> sessions_;
  std::unique_ptr<v1::CaptureService::Stub> captures_;
  std::unique_ptr<v1::CalibrationService::Stub> jobs_;
  std::unique_ptr<grpc::health::v1::Health::Stub> health_;
};

TEST_F(ServerTest, HealthReportsServing) {
  EXPECT_EQ(Health(""), grpc::health::v1::HealthCheckResponse::SERVING);
  EXPECT_EQ(Health("calib.v1.CalibrationService"), grpc::health::v1::HealthCheckResponse::SERVING);
}

TEST_F(ServerTest, ReflectionListsTheServices) {
  // grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo through a generic stub
  // (Debian ships no reflection stubs): the request is ServerReflectionRequest{list_services
  // = ""} (field 7, length 0), the answer lists the services by name.
  grpc::GenericStub stub(channel_);
  grpc::CompletionQueue cq;
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
  auto call =
      stub.PrepareCall(&ctx, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
  void* tag = nullptr;
  bool ok = false;
  auto step = [&](int id) {
    EXPECT_TRUE(cq.Next(&tag, &ok));
    EXPECT_EQ(tag, reinterpret_cast<void*>(static_cast<intptr_t>(id)));
    return ok;
  };
  call->StartCall(reinterpret_cast<void*>(1));
  ASSERT_TRUE(step(1));
  const char request[] = {0x3a, 0x00};
  grpc::Slice slice(request, sizeof(request));
  grpc::ByteBuffer out(&slice, 1);
  call->Write(out, reinterpret_cast<void*>(2));
  ASSERT_TRUE(step(2));
  grpc::ByteBuffer in;
  call->Read(&in, reinterpret_cast<void*>(3));
  ASSERT_TRUE(step(3));
  call->WritesDone(reinterpret_cast<void*>(4));
  step(4);
  grpc::Status status;
  call->Finish(&status, reinterpret_cast<void*>(5));
  step(5);
  std::vector<grpc::Slice> slices;
  ASSERT_TRUE(in.Dump(&slices).ok());
  std::string bytes;
  for (const grpc::Slice& sl : slices) {
    bytes.append(reinterpret_cast<const char*>(sl.begin()), sl.size());
  }
  for (const char* service :
       {"calib.v1.RobotService", "calib.v1.SessionService", "calib.v1.CaptureService",
        "calib.v1.CalibrationService", "grpc.health.v1.Health"}) {
    EXPECT_THAT(bytes, HasSubstr(service));
  }
}

TEST_F(ServerTest, ASecondServerOnTheSamePortIsRefused) {
  ServerConfig other = config_;
  other.port = server_->port();
  other.data_dir = TempPath("other");
  absl::StatusOr<std::unique_ptr<CalibServer>> s = CalibServer::Start(other);
  EXPECT_EQ(s.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(s.status().message(), HasSubstr("cannot listen"));
}

TEST_F(ServerTest, ASecondServerOnTheSameDataDirIsRefused) {
  ServerConfig other = config_;  // same data_dir, another free port
  absl::StatusOr<std::unique_ptr<CalibServer>> s = CalibServer::Start(other);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_TRUE(IsDataDirInUse(s.status()));
  EXPECT_THAT(s.status().message(), HasSubstr(config_.data_dir));
  // Once the first has stopped, the directory is free again.
  StopServer();
  s = CalibServer::Start(other);
  EXPECT_TRUE(s.ok()) << s.status();
}

TEST_F(ServerTest, RobotModels) {
  {
    grpc::ClientContext ctx;
    v1::ListRobotModelsResponse resp;
    ASSERT_TRUE(robots_->ListRobotModels(&ctx, {}, &resp).ok());
    bool found = false;
    for (const auto& m : resp.robot_models()) {
      if (m.name() == "rb5-850") {
        found = true;
        EXPECT_TRUE(m.builtin());
        EXPECT_EQ(m.joint_count(), 6);
        EXPECT_DOUBLE_EQ(m.links(1).a_mm(), 425);  // paper Table 2
        EXPECT_DOUBLE_EQ(m.tool_offset_mm().z(), -88);
      }
    }
    EXPECT_TRUE(found);
  }
  {
    grpc::ClientContext ctx;
    v1::GetRobotModelRequest req;
    req.set_name("no-such-arm");
    v1::RobotModel m;
    grpc::Status st = robots_->GetRobotModel(&ctx, req, &m);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);
    EXPECT_THAT(st.error_message(), HasSubstr("rb5-850"));  // lists the known ones
  }
  kinematics::RobotModel custom = kinematics::Ur5e();
  custom.name = "cell7-ur5e";
  custom.links[2].a_mm += 0.5;
  const std::string text = kinematics::ModelToYaml(custom);
  {
    grpc::ClientContext ctx;
    v1::CreateRobotModelRequest req;
    req.set_model_text(text);
    v1::RobotModel m;
    grpc::Status st = robots_->CreateRobotModel(&ctx, req, &m);
    ASSERT_TRUE(st.ok()) << st.error_message();
    EXPECT_EQ(m.name(), "cell7-ur5e");
    EXPECT_FALSE(m.builtin());
    EXPECT_DOUBLE_EQ(m.links(2).a_mm(), custom.links[2].a_mm);
  }
  for (const auto& [name, body, code] :
       std::vector<std::tuple<std::string, std::string, grpc::StatusCode>>{
           {"", text, grpc::StatusCode::ALREADY_EXISTS},
           {"rb5-850", text, grpc::StatusCode::ALREADY_EXISTS},
           {"x", "links: [oops", grpc::StatusCode::INVALID_ARGUMENT},
           {"x", "", grpc::StatusCode::INVALID_ARGUMENT},
           {"bad name!", text, grpc::StatusCode::INVALID_ARGUMENT}}) {
    grpc::ClientContext ctx;
    v1::CreateRobotModelRequest req;
    req.set_name(name);
    req.set_model_text(body);
    v1::RobotModel m;
    EXPECT_EQ(robots_->CreateRobotModel(&ctx, req, &m).error_code(), code) << name;
  }
  // A URDF chain, converted on the server; model_text and urdf_text together are refused.
  const std::string urdf =
      "<robot name='slide'><link name='a'/><link name='b'/><link name='c'/>"
      "<joint name='j1' type='prismatic'><parent link='a'/><child link='b'/>"
      "<axis xyz='1 0 0'/><limit lower='0' upper='0.5' effort='1' velocity='1'/></joint>"
      "<joint name='j2' type='continuous'><parent link='b'/><child link='c'/>"
      "<origin xyz='0 0 0.1'/><axis xyz='0 0 1'/></joint></robot>";
  for (const auto& [model_text, tip, code, message] :
       std::vector<std::tuple<std::string, std::string, grpc::StatusCode, std::string>>{
           {"", "c", grpc::StatusCode::OK, ""},
           {"", "d", grpc::StatusCode::INVALID_ARGUMENT, "no link 'd'"},
           {text, "c", grpc::StatusCode::INVALID_ARGUMENT, "not both"}}) {
    grpc::ClientContext ctx;
    v1::CreateRobotModelRequest req;
    req.set_model_text(model_text);
    req.set_urdf_text(urdf);
    req.set_base_link("a");
    req.set_tip_link(tip);
    v1::RobotModel m;
    const grpc::Status st = robots_->CreateRobotModel(&ctx, req, &m);
    EXPECT_EQ(st.error_code(), code) << st.error_message();
    EXPECT_THAT(st.error_message(), HasSubstr(message));
    if (st.ok()) {
      EXPECT_EQ(m.name(), "slide");
      EXPECT_EQ(m.links(0).joint_type(), v1::JOINT_TYPE_PRISMATIC);
      EXPECT_DOUBLE_EQ(m.links(0).joint_max_mm(), 500);
      EXPECT_DOUBLE_EQ(m.links(1).joint_max_deg(), 360);
      EXPECT_THAT(m.description(), HasSubstr("URDF"));
    }
  }
  // A session on the custom model uses its joint count.
  grpc::ClientContext ctx;
  v1::CreateSessionRequest req;
  req.set_robot_model("cell7-ur5e");
  v1::Session s;
  ASSERT_TRUE(sessions_->CreateSession(&ctx, req, &s).ok());
  EXPECT_EQ(s.joint_count(), 6);
}

TEST_F(ServerTest, SessionsCrudPaginationAndErrors) {
  {
    grpc::ClientContext ctx;
    v1::CreateSessionRequest req;
    req.set_robot_model("no-such-arm");
    v1::Session s;
    EXPECT_EQ(sessions_->CreateSession(&ctx, req, &s).error_code(), grpc::StatusCode::NOT_FOUND);
  }
  {
    grpc::ClientContext ctx;
    v1::CreateSessionRequest req;
    req.set_robot_model("rb5-850");
    req.mutable_jig()->set_leg_length_mm(-3);
    v1::Session s;
    EXPECT_EQ(sessions_->CreateSession(&ctx, req, &s).error_code(),
              grpc::StatusCode::INVALID_ARGUMENT);
  }
  std::vector<std::string> ids;
  for (int i = 0; i < 5; ++i) ids.push_back(NewSession());
  std::vector<std::string> seen;
  std::string token;
  do {
    grpc::ClientContext ctx;
    v1::ListSessionsRequest req;
    req.set_page_size(2);
    req.set_page_token(token);
    v1::ListSessionsResponse resp;
    ASSERT_TRUE(sessions_->ListSessions(&ctx, req, &resp).ok());
    for (const auto& s : resp.sessions()) seen.push_back(s.session_id());
    token = resp.next_page_token();
  } while (!token.empty());
  EXPECT_EQ(seen, (std::vector<std::string>{ids[4], ids[3], ids[2], ids[1], ids[0]}));
  {
    grpc::ClientContext ctx;
    v1::ListSessionsRequest req;
    req.set_page_token("not-a-token");
    v1::ListSessionsResponse resp;
    EXPECT_EQ(sessions_->ListSessions(&ctx, req, &resp).error_code(),
              grpc::StatusCode::INVALID_ARGUMENT);
  }
  {
    grpc::ClientContext ctx;
    v1::DeleteSessionRequest req;
    req.set_session_id(ids[0]);
    v1::DeleteSessionResponse resp;
    ASSERT_TRUE(sessions_->DeleteSession(&ctx, req, &resp).ok());
  }
  {
    grpc::ClientContext ctx;
    v1::GetSessionRequest req;
    req.set_session_id(ids[0]);
    v1::Session s;
    EXPECT_EQ(sessions_->GetSession(&ctx, req, &s).error_code(), grpc::StatusCode::NOT_FOUND);
  }
  // The session limit (20 here).
  grpc::StatusCode last = grpc::StatusCode::OK;
  for (int i = 0; i < 20 && last == grpc::StatusCode::OK; ++i) {
    grpc::ClientContext ctx;
    v1::CreateSessionRequest req;
    req.set_robot_model("rb5-850");
    v1::Session s;
    last = sessions_->CreateSession(&ctx, req, &s).error_code();
  }
  EXPECT_EQ(last, grpc::StatusCode::RESOURCE_EXHAUSTED);
}

TEST_F(ServerTest, UploadEstimatesTheApexAndStoresTheScan) {
  const std::string sid = NewSession();
  const Scan scan = JigScan(Eigen::Vector3d(20, -30, 700), 5);
  v1::UploadCaptureResponse resp;
  // 1000-byte chunks: points straddle chunk boundaries.
  grpc::Status st = Upload(Header(sid, 3, scan.points), scan.bytes, 1000, &resp);
  ASSERT_TRUE(st.ok()) << st.error_message();
  const v1::Capture& c = resp.capture();
  EXPECT_EQ(c.state(), v1::CAPTURE_STATE_ACCEPTED) << c.rejection_reason();
  EXPECT_EQ(c.source(), v1::CAPTURE_SOURCE_SCAN);
  EXPECT_EQ(c.point_count(), scan.points);
  // Simulator truth: the refined estimator is at the micrometre level on this scan.
  const Eigen::Vector3d apex(c.apex_mm().x(), c.apex_mm().y(), c.apex_mm().z());
  EXPECT_LT((apex - scan.true_apex_mm).norm(), 0.02);
  EXPECT_EQ(c.feature().face_normals_size(), 3);
  EXPECT_EQ(c.feature().faces_size(), 3);
  EXPECT_GT(c.feature().faces(0).point_count(), 100);
  EXPECT_DOUBLE_EQ(c.feature().apex_mm().x(), c.apex_mm().x());
  ASSERT_EQ(c.joints_deg_size(), 6);
  EXPECT_DOUBLE_EQ(c.joints_deg(5), 50.0);

  // Stored: Get returns the same, and the raw scan is kept bit for bit.
  grpc::ClientContext ctx;
  v1::GetCaptureRequest req;
  req.set_session_id(sid);
  req.set_pose_id(3);
  v1::Capture got;
  ASSERT_TRUE(captures_->GetCapture(&ctx, req, &got).ok());
  EXPECT_EQ(got.apex_mm().z(), c.apex_mm().z());
  EXPECT_EQ(got.feature().faces(1).point_count(), c.feature().faces(1).point_count());
  StopServer();
  auto store = storage::Store::Open(config_.data_dir + "/calib.db");
  ASSERT_TRUE(store.ok());
  EXPECT_EQ(*(*store)->GetCaptureScan(sid, 3), scan.bytes);
}

TEST_F(ServerTest, UploadErrorPathsStoreNothing) {
  const std::string sid = NewSession();
  const Scan scan = JigScan(Eigen::Vector3d(0, 0, 650), 9);
  struct Case {
    std::string name;
    v1::UploadCaptureHeader header;
    std::string payload;
    size_t chunk;
    grpc::StatusCode code;
    std::string message;
    bool send_header = true;
  };
  std::string nan_payload = scan.bytes;
  const float nan = std::nanf("");
  std::memcpy(nan_payload.data() + 12 * 17 + 4, &nan, 4);
  v1::UploadCaptureHeader bad_format = Header(sid, 1, scan.points);
  bad_format.set_point_format(v1::POINT_FORMAT_UNSPECIFIED);
  std::vector<Case> cases = {
      {"unknown session", Header("s-999999", 1, scan.points), scan.bytes, 65536,
       grpc::StatusCode::NOT_FOUND, "s-999999"},
      {"wrong joint count", Header(sid, 1, scan.points, 5), scan.bytes, 65536,
       grpc::StatusCode::INVALID_ARGUMENT, "has 6 joints"},
      {"fewer bytes than announced", Header(sid, 1, scan.points + 10), scan.bytes, 65536,
       grpc::StatusCode::INVALID_ARGUMENT, "point count mismatch"},
      {"more bytes than announced", Header(sid, 1, scan.points - 10), scan.bytes, 65536,
       grpc::StatusCode::INVALID_ARGUMENT, "point count mismatch"},
      {"NaN point", Header(sid, 1, scan.points), nan_payload, 65536,
       grpc::StatusCode::INVALID_ARGUMENT, "point 17"},
      {"empty scan", Header(sid, 1, 0), "", 65536, grpc::StatusCode::INVALID_ARGUMENT, "empty"},
      {"chunk too large", Header(sid, 1, scan.points), scan.bytes, (1 << 20) + 12,
       grpc::StatusCode::RESOURCE_EXHAUSTED, "limit"},
      {"too many points", Header(sid, 1, 300'000), std::string(12, '\0'), 65536,
       grpc::StatusCode::RESOURCE_EXHAUSTED, "max_scan_points"},
      {"unknown point format", bad_format, scan.bytes, 65536, grpc::StatusCode::INVALID_ARGUMENT,
       "POINT_FORMAT_XYZ_F32_LE"},
      {"negative pose id", Header(sid, -2, scan.points), scan.bytes, 65536,
       grpc::StatusCode::INVALID_ARGUMENT, "negative"},
      {"no header", Header(sid, 1, scan.points), scan.bytes, 65536,
       grpc::StatusCode::INVALID_ARGUMENT, "header", false},
  };
  // A chunk above 1 MiB needs a bigger payload.
  cases[6].payload = std::string(120'000 * 12, '\0');
  cases[6].header.set_point_count(120'000);
  for (const Case& c : cases) {
    v1::UploadCaptureResponse resp;
    grpc::Status st = Upload(c.header, c.payload, c.chunk, &resp, c.send_header);
    EXPECT_EQ(st.error_code(), c.code) << c.name << ": " << st.error_message();
    EXPECT_THAT(st.error_message(), HasSubstr(c.message)) << c.name;
  }
  EXPECT_EQ(CaptureCount(sid), 0);
  // Wrong joint angles.
  v1::UploadCaptureHeader h = Header(sid, 1, scan.points);
  h.set_joints_deg(2, std::nan(""));
  v1::UploadCaptureResponse resp;
  EXPECT_EQ(Upload(h, scan.bytes, 65536, &resp).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(CaptureCount(sid), 0);

  // The good upload works after all that, once; the second is ALREADY_EXISTS.
  ASSERT_TRUE(Upload(Header(sid, 1, scan.points), scan.bytes, 65536, &resp).ok());
  grpc::Status dup = Upload(Header(sid, 1, scan.points), scan.bytes, 65536, &resp);
  EXPECT_EQ(dup.error_code(), grpc::StatusCode::ALREADY_EXISTS);
  EXPECT_THAT(dup.error_message(), HasSubstr("pose_id 1"));
  EXPECT_EQ(CaptureCount(sid), 1);
}

TEST_F(ServerTest, DuplicatePoseIsRefusedRightAfterTheHeader) {
  // The pose is taken; the client sends only the header and keeps the stream open (no
  // chunk, no half-close): the answer must come from the header alone, before the server
  // would wait for the scan. Without that check the call would only end at its deadline.
  const std::string sid = NewSession();
  AddMeasured(sid, TruePoses(1, 0.02, 3));
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  v1::UploadCaptureResponse resp;
  const UploadWriter writer = StartUpload(&ctx, &resp, Header(sid, 0, 20000));
  const grpc::Status st = writer->Finish();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::ALREADY_EXISTS)
      << base::GrpcCodeName(st.error_code()) << ": " << st.error_message();
  EXPECT_THAT(st.error_message(), HasSubstr("pose_id 0"));
  EXPECT_EQ(CaptureCount(sid), 1);
}

TEST_F(ServerTest, SessionLimitIsExact) {
  StopServer();
  config_.max_sessions = 3;
  StartServer();
  std::vector<std::string> ids;
  for (int i = 0; i < 3; ++i) ids.push_back(NewSession());
  auto create = [&] {
    grpc::ClientContext ctx;
    v1::CreateSessionRequest req;
    req.set_robot_model("rb5-850");
    v1::Session s;
    return sessions_->CreateSession(&ctx, req, &s);
  };
  const grpc::Status fourth = create();
  EXPECT_EQ(fourth.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << fourth.error_message();
  // Deleting one makes room for exactly one.
  grpc::ClientContext ctx;
  v1::DeleteSessionRequest del;
  del.set_session_id(ids[1]);
  v1::DeleteSessionResponse dresp;
  ASSERT_TRUE(sessions_->DeleteSession(&ctx, del, &dresp).ok());
  EXPECT_TRUE(create().ok());
  EXPECT_EQ(create().error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
}

TEST_F(ServerTest, ScanWithoutJigIsStoredRejectedAndCanBeReplaced) {
  const std::string sid = NewSession();
  const Scan wall = JigScan(Eigen::Vector3d(0, 0, 700), 4, /*with_jig=*/false);
  v1::UploadCaptureResponse resp;
  grpc::Status st = Upload(Header(sid, 8, wall.points), wall.bytes, 1 << 20, &resp);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(resp.capture().state(), v1::CAPTURE_STATE_REJECTED);
  EXPECT_FALSE(resp.capture().rejection_reason().empty());
  const v1::Session counted = GetSession(sid);
  EXPECT_EQ(counted.capture_count(), 1);
  EXPECT_EQ(counted.accepted_capture_count(), 0);
  // Re-processing the stored scan gives the same verdict (same seed, same scan).
  {
    v1::Capture again;
    ASSERT_TRUE(Reprocess(sid, 8, &again).ok());
    EXPECT_EQ(again.state(), v1::CAPTURE_STATE_REJECTED);
    EXPECT_EQ(again.rejection_reason(), resp.capture().rejection_reason());
  }
  const Scan good = JigScan(Eigen::Vector3d(0, 0, 700), 4);
  ASSERT_TRUE(Upload(Header(sid, 8, good.points), good.bytes, 1 << 20, &resp).ok());
  EXPECT_EQ(resp.capture().state(), v1::CAPTURE_STATE_ACCEPTED);
  EXPECT_EQ(CaptureCount(sid), 1);
  // And for the accepted one: the same apex, bit for bit.
  v1::Capture again;
  ASSERT_TRUE(Reprocess(sid, 8, &again).ok());
  EXPECT_EQ(again.state(), v1::CAPTURE_STATE_ACCEPTED);
  EXPECT_EQ(again.apex_mm().x(), resp.capture().apex_mm().x());
  EXPECT_EQ(again.apex_mm().z(), resp.capture().apex_mm().z());
  EXPECT_EQ(Reprocess(sid, 9, &again).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(ServerTest, CancelledUploadStoresNothing) {
  StopServer();
  auto outcomes = std::make_shared<testutil::UploadOutcomes>();
  hooks_.on_upload_finished = [outcomes](const absl::Status& s) { outcomes->Add(s); };
  StartServer();
  const std::unique_ptr<OpenJigUpload> upload = StartJigUpload(4, 2);
  const std::string& sid = upload->sid;
  const Scan& scan = upload->scan;
  SendChunk(upload->writer, scan.bytes.substr(0, 6000));
  upload->ctx.TryCancel();  // the client goes away mid-stream
  EXPECT_EQ(upload->writer->Finish().error_code(), grpc::StatusCode::CANCELLED);
  // The server side finishes on its own thread: wait until it has.
  const absl::Status server_side = outcomes->WaitFor(1, kPatience);
  ASSERT_NE(server_side.code(), absl::StatusCode::kDeadlineExceeded) << server_side;
  // CANCELLED, or the size mismatch when the broken stream ends before gRPC marks the
  // call cancelled: either way an error, nothing stored.
  EXPECT_FALSE(server_side.ok());
  EXPECT_EQ(CaptureCount(sid), 0);
  v1::UploadCaptureResponse resp;
  EXPECT_TRUE(Upload(Header(sid, 4, scan.points), scan.bytes, 65536, &resp).ok());
}

TEST_F(ServerTest, MeasuredCaptureErrors) {
  const std::string sid = NewSession();
  auto add = [&](const std::string& session, int pose, std::vector<double> q, double x) {
    grpc::ClientContext ctx;
    v1::AddMeasuredCaptureRequest req;
    req.set_session_id(session);
    req.set_pose_id(pose);
    for (double v : q) req.add_joints_deg(v);
    req.mutable_apex_mm()->set_x(x);
    req.mutable_apex_mm()->set_z(700);
    v1::Capture c;
    return captures_->AddMeasuredCapture(&ctx, req, &c).error_code();
  };
  const std::vector<double> q6 = {0, 10, 80, 100, -90, 0};
  EXPECT_EQ(add(sid, 0, q6, 1), grpc::StatusCode::OK);
  EXPECT_EQ(add(sid, 0, q6, 1), grpc::StatusCode::ALREADY_EXISTS);
  EXPECT_EQ(add(sid, 1, {0, 1, 2}, 1), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(add(sid, 1, q6, std::nan("")), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(add(sid, 1, {0, 10, 80, 100, -90, 1e6}, 1), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(add("s-nope", 1, q6, 1), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(CaptureCount(sid), 1);
  {
    v1::Capture c;
    EXPECT_EQ(Reprocess(sid, 0, &c).error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  }
  grpc::ClientContext ctx;
  v1::DeleteCaptureRequest del;
  del.set_session_id(sid);
  del.set_pose_id(0);
  v1::DeleteCaptureResponse dresp;
  EXPECT_TRUE(captures_->DeleteCapture(&ctx, del, &dresp).ok());
  grpc::ClientContext ctx2;
  EXPECT_EQ(captures_->DeleteCapture(&ctx2, del, &dresp).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(ServerTest, CalibrationJobRunsToAResultThatMatchesTheLibrary) {
  const std::string sid = NewSession();
  const std::vector<Pose> poses = TruePoses(30, 0.02, 1);
  AddMeasured(sid, poses);
  v1::SubmitCalibrationRequest req;
  req.set_session_id(sid);
  req.set_display_name("first");
  req.mutable_split()->set_test_fraction(0.2);
  req.mutable_split()->set_seed(3);
  v1::Job job;
  grpc::Status st = Submit(req, &job);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(job.name(), "jobs/" + job.job_id());
  EXPECT_FALSE(job.done());
  EXPECT_EQ(job.capture_count(), 30);
  int messages = 0;
  const v1::Job done = WatchUntilDone(job.job_id(), &messages);
  ASSERT_TRUE(done.done());
  ASSERT_EQ(done.state(), v1::JOB_STATE_SUCCEEDED) << done.error().message();
  EXPECT_GE(messages, 1);
  EXPECT_EQ(done.attempt(), 1);
  const v1::CalibrationResult& r = done.result();

  // The same computation through the library directly (the server must not change it).
  std::vector<calibration::Observation> obs;
  for (size_t i = 0; i < poses.size(); ++i) {
    obs.push_back(
        {static_cast<std::int32_t>(i), poses[i].joints_deg, poses[i].apex_mm, std::nullopt});
  }
  calibration::CalibrationOptions o;
  o.split.test_fraction = 0.2;
  o.split.seed = 3;
  absl::StatusOr<calibration::CalibrationResult> direct =
      calibration::Calibrate(kinematics::Rb5_850(), obs, o);
  ASSERT_TRUE(direct.ok()) << direct.status();
  EXPECT_EQ(r.parameters_size(), static_cast<int>(direct->parameters.size()));
  for (int i = 0; i < r.parameters_size(); ++i) {
    EXPECT_EQ(r.parameters(i).name(), direct->parameters[i].name);
    EXPECT_DOUBLE_EQ(r.parameters(i).value(), direct->parameters[i].value);
  }
  EXPECT_DOUBLE_EQ(r.stats().test_after().rms_mm(), direct->stats.test_after.rms_mm);
  EXPECT_EQ(r.diagnostics().test_pose_ids_size(), direct->diagnostics.num_test_poses);
  EXPECT_EQ(r.history_size(), static_cast<int>(direct->history.size()));
  // And it calibrates: held-out errors drop to near the 0.02 mm noise.
  EXPECT_GT(r.stats().test_before().rms_mm(), 0.5);
  EXPECT_LT(r.stats().test_after().rms_mm(), 0.1);
  // One schema: the message is the result; the deprecated JSON copy is no longer filled.
  EXPECT_TRUE(r.result_json().empty());
  EXPECT_FALSE(r.calibrated_model_text().empty());
  EXPECT_TRUE(kinematics::ParseModelYaml(r.calibrated_model_text()).ok());

  // GetJob and GetJobResult give the same result; ListJobs lists it without the result.
  {
    grpc::ClientContext ctx;
    v1::GetJobResultRequest greq;
    greq.set_job_id(job.job_id());
    v1::CalibrationResult again;
    ASSERT_TRUE(jobs_->GetJobResult(&ctx, greq, &again).ok());
    EXPECT_EQ(again.SerializeAsString(), r.SerializeAsString());
  }
  {
    grpc::ClientContext ctx;
    v1::ListJobsRequest lreq;
    lreq.set_session_id(sid);
    v1::ListJobsResponse lresp;
    ASSERT_TRUE(jobs_->ListJobs(&ctx, lreq, &lresp).ok());
    ASSERT_EQ(lresp.jobs_size(), 1);
    EXPECT_FALSE(lresp.jobs(0).has_result());
    EXPECT_EQ(lresp.jobs(0).state(), v1::JOB_STATE_SUCCEEDED);
  }
  // A session with a finished job can be deleted.
  grpc::ClientContext ctx;
  v1::DeleteSessionRequest dreq;
  dreq.set_session_id(sid);
  v1::DeleteSessionResponse dresp;
  EXPECT_TRUE(sessions_->DeleteSession(&ctx, dreq, &dresp).ok());
}

TEST_F(ServerTest, SubmitErrors) {
  const std::string sid = NewSession();
  AddMeasured(sid, TruePoses(3, 0.02, 2));
  v1::SubmitCalibrationRequest req;
  req.set_session_id(sid);
  v1::Job job;
  grpc::Status st = Submit(req, &job);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(st.error_message(), HasSubstr("3 accepted captures"));
  req.set_session_id("s-nope");
  EXPECT_EQ(Submit(req, &job).error_code(), grpc::StatusCode::NOT_FOUND);
  req.set_session_id(sid);
  req.mutable_options()->set_max_iterations(-4);
  EXPECT_EQ(Submit(req, &job).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  req.mutable_options()->set_max_iterations(0);
  req.mutable_options()->set_method(static_cast<v1::Method>(77));
  EXPECT_EQ(Submit(req, &job).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  req.mutable_options()->set_method(v1::METHOD_PAPER);
  req.set_deadline_seconds(-1);
  EXPECT_EQ(Submit(req, &job).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  // Unknown job ids.
  grpc::ClientContext ctx;
  v1::GetJobRequest g;
  g.set_job_id("j-404");
  EXPECT_EQ(jobs_->GetJob(&ctx, g, &job).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(ServerTest, JobErrorsLandInTheJob) {
  // A pose pair closer than min_pose_separation_deg passes the submit checks but fails in
  // the library: the job FAILS with the library's message, the submit call succeeded.
  const std::string sid = NewSession();
  std::vector<Pose> poses = TruePoses(8, 0.02, 4);
  poses[5].joints_deg = poses[2].joints_deg;
  AddMeasured(sid, poses);
  v1::SubmitCalibrationRequest req;
  req.set_session_id(sid);
  v1::Job job;
  ASSERT_TRUE(Submit(req, &job).ok());
  const v1::Job done = WatchUntilDone(job.job_id());
  EXPECT_EQ(done.state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(done.error().code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_FALSE(done.error().message().empty());
  grpc::ClientContext ctx;
  v1::GetJobResultRequest greq;
  greq.set_job_id(job.job_id());
  v1::CalibrationResult r;
  EXPECT_EQ(jobs_->GetJobResult(&ctx, greq, &r).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
}

TEST_F(ServerTest, DeadlineFailsTheJob) {
  const std::string sid = NewSession();
  AddMeasured(sid, TruePoses(20, 0.02, 5));
  v1::SubmitCalibrationRequest req;
  req.set_session_id(sid);
  req.set_deadline_seconds(1e-9);  // over at the first progress report
  v1::Job job;
  ASSERT_TRUE(Submit(req, &job).ok());
  const v1::Job done = WatchUntilDone(job.job_id());
  EXPECT_EQ(done.state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(done.error().code(), static_cast<int>(grpc::StatusCode::DEADLINE_EXCEEDED));
  EXPECT_THAT(done.error().message(), HasSubstr("deadline"));
}

TEST_F(ServerTest, CancelQueuedAndRunningJobs) {
  // Hold the (single) worker inside the first job's first iteration until both cancel
  // requests were made, so the test sees a running and a queued job deterministically.
  StopServer();
  hooks_.runner.on_progress = [this](const std::string&, int iteration) {
    if (iteration == 0 && !in_job_.HasBeenNotified()) {
      in_job_.Notify();
      release_job_.WaitForNotification();
    }
  };
  StartServer();
  const std::string sid = NewSession();
  AddMeasured(sid, TruePoses(20, 0.02, 6));
  v1::SubmitCalibrationRequest req;
  req.set_session_id(sid);
  v1::Job first;
  v1::Job second;
  ASSERT_TRUE(Submit(req, &first).ok());
  ASSERT_TRUE(Submit(req, &second).ok());
  ASSERT_TRUE(in_job_.WaitForNotificationWithTimeout(kPatience))
      << "the worker never reported iteration 0 of job " << first.job_id();
  EXPECT_EQ(GetJob(first.job_id()).state(), v1::JOB_STATE_RUNNING);
  for (const std::string& id : {second.job_id(), first.job_id()}) {
    grpc::ClientContext ctx;
    v1::CancelJobRequest c;
    c.set_job_id(id);
    v1::Job j;
    ASSERT_TRUE(jobs_->CancelJob(&ctx, c, &j).ok());
    if (id == second.job_id()) {
      EXPECT_EQ(j.state(), v1::JOB_STATE_CANCELLED);  // queued: at once
      EXPECT_TRUE(j.done());
    } else {
      EXPECT_EQ(j.state(), v1::JOB_STATE_RUNNING);  // running: at its next iteration
    }
  }
  release_job_.Notify();
  const v1::Job a = WatchUntilDone(first.job_id());
  const v1::Job b = WatchUntilDone(second.job_id());
  EXPECT_EQ(a.state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(a.error().code(), static_cast<int>(grpc::StatusCode::CANCELLED));
  EXPECT_FALSE(a.has_result());
  EXPECT_EQ(a.attempt(), 1);
  EXPECT_EQ(b.state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(b.attempt(), 0);  // never started
  // Cancelling a finished job is a no-op that returns it.
  grpc::ClientContext ctx;
  v1::CancelJobRequest c;
  c.set_job_id(first.job_id());
  v1::Job j;
  ASSERT_TRUE(jobs_->CancelJob(&ctx, c, &j).ok());
  EXPECT_EQ(j.state(), v1::JOB_STATE_CANCELLED);
  grpc::ClientContext ctx2;
  c.set_job_id("j-404");
  EXPECT_EQ(jobs_->CancelJob(&ctx2, c, &j).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(ServerTest, RestartKeepsDataAndRecoversInterruptedJobs) {
  const std::string sid = NewSession();
  const std::vector<Pose> poses = TruePoses(12, 0.02, 7);
  AddMeasured(sid, poses);
  StopServer();

  // Simulate a crash while jobs ran: one RUNNING on its first attempt, one RUNNING on
  // its last allowed attempt, one QUEUED.
  std::string interrupted, exhausted, queued;
  {
    auto store = storage::Store::Open(config_.data_dir + "/calib.db");
    ASSERT_TRUE(store.ok()) << store.status();
    v1::SubmitCalibrationRequest req;
    req.set_session_id(sid);
    storage::JobRecord rec;
    rec.session_id = sid;
    req.SerializeToString(&rec.request_data);
    interrupted = (*store)->CreateJob(rec)->job_id;
    ASSERT_TRUE((*store)->StartJob(interrupted).ok());
    exhausted = (*store)->CreateJob(rec)->job_id;
    for (int i = 0; i < config_.max_job_attempts; ++i) {
      ASSERT_TRUE((*store)->StartJob(exhausted).ok());
      if (i + 1 < config_.max_job_attempts) {
        ASSERT_TRUE((*store)->RequeueJob(exhausted, "test").ok());
      }
    }
    queued = (*store)->CreateJob(rec)->job_id;
  }
  StartServer();
  EXPECT_EQ(CaptureCount(sid), 12);
  // The recovery is done before the server serves: no job may still be RUNNING on the
  // attempt the crash interrupted. Checked at once, so that a recovery that leaves a job
  // RUNNING fails here instead of in a watch that never ends.
  const v1::Job recovered = GetJob(interrupted);
  ASSERT_FALSE(recovered.state() == v1::JOB_STATE_RUNNING && recovered.attempt() == 1)
      << "job " << interrupted << " is still RUNNING on attempt 1 after the restart";
  ASSERT_TRUE(GetJob(exhausted).done())
      << "job " << exhausted << " (max_job_attempts used) is not done after the restart";
  // 12 poses: each job takes well under a second; the watches are bounded by seconds.
  constexpr absl::Duration kJobWait = absl::Seconds(10);
  const v1::Job a = WatchUntilDone(interrupted, nullptr, kJobWait);
  EXPECT_EQ(a.state(), v1::JOB_STATE_SUCCEEDED) << a.error().message();
  EXPECT_EQ(a.attempt(), 2);
  const v1::Job b = WatchUntilDone(exhausted, nullptr, kJobWait);
  EXPECT_EQ(b.state(), v1::JOB_STATE_FAILED);
  EXPECT_EQ(b.error().code(), static_cast<int>(grpc::StatusCode::ABORTED));
  const v1::Job c = WatchUntilDone(queued, nullptr, kJobWait);
  EXPECT_EQ(c.state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(c.attempt(), 1);
}

TEST_F(ServerTest, ShutdownDrainsAnInFlightUpload) {
  StopServer();
  auto drain_started = std::make_shared<base::Notification>();
  hooks_.on_drain_started = [drain_started] {
    if (!drain_started->HasBeenNotified()) drain_started->Notify();
  };
  StartServer();
  const std::unique_ptr<OpenJigUpload> upload = StartJigUpload(0, 12);
  const std::string& sid = upload->sid;
  const Scan& scan = upload->scan;
  const UploadWriter& writer = upload->writer;
  const size_t half = scan.bytes.size() / 2;
  ASSERT_TRUE(SendChunk(writer, scan.bytes.substr(0, half)));
  // SIGTERM arrives mid-upload; the drain (10 s) lets the call finish.
  std::thread stopper([&] { server_->Shutdown(10.0); });
  // Past the NOT_SERVING window, the server drains: it takes no new calls, but the
  // upload in flight goes on.
  ASSERT_TRUE(drain_started->WaitForNotificationWithTimeout(kPatience))
      << "Shutdown never reached the drain";
  EXPECT_TRUE(NewCallsAreRefusedWithin(kPatience)) << "the server still takes new calls";
  EXPECT_TRUE(SendChunk(writer, scan.bytes.substr(half)));
  writer->WritesDone();
  const grpc::Status st = writer->Finish();
  stopper.join();
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(upload->resp.capture().state(), v1::CAPTURE_STATE_ACCEPTED);
  // It was stored whole: visible after a restart.
  server_.reset();
  StartServer();
  EXPECT_EQ(CaptureCount(sid), 1);
}

TEST_F(ServerTest, ShutdownReportsNotServingThenStops) {
  std::atomic<bool> stopped{false};
  std::thread stopper([&] {
    server_->Shutdown(1.0);
    stopped = true;
  });
  bool saw_not_serving = false;
  for (int i = 0; i < 40 && !stopped && !saw_not_serving; ++i) {
    saw_not_serving = Health("") == grpc::health::v1::HealthCheckResponse::NOT_SERVING;
    if (!saw_not_serving) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  stopper.join();
  EXPECT_TRUE(saw_not_serving);
  // After the stop nothing answers.
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(500));
  v1::ListRobotModelsResponse resp;
  EXPECT_FALSE(robots_->ListRobotModels(&ctx, {}, &resp).ok());
}

}  // namespace
}  // namespace calib::server
