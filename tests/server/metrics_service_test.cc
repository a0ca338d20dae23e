// calibd in process with its metrics endpoint on: a few RPCs (one failing with a known
// code, uploads of a small scan with and without a jig, a refused upload, an unknown
// method, measured captures and a calibration job), then GET /metrics over a plain socket,
// parsed with an independent reader of the text format (metrics_text.h): the exact
// counts and label sets those calls caused.
#include <arpa/inet.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <map>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "calib/v1/capture.grpc.pb.h"
#include "calib/v1/job.grpc.pb.h"
#include "calib/v1/session.grpc.pb.h"
#include "gmock/gmock.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "gtest/gtest.h"
#include "metrics_text.h"
#include "server/rpc_metrics.h"
#include "server/server.h"
#include "test_util.h"

namespace calib::server {
namespace {

namespace v1 = ::calib::v1;
using ::testing::HasSubstr;
using testutil::JigScan;
using testutil::MetricsText;
using testutil::ParseMetricsText;
using testutil::Scan;

constexpr absl::Duration kPatience = absl::Seconds(60);

struct HttpResponse {
  int status = 0;
  std::string head;
  std::string body;
};

// GET `path` from 127.0.0.1:port with HTTP/1.0 (the server closes the connection after
// the answer), read to the end. Status 0 when the connection fails.
HttpResponse HttpGet(int port, const std::string& path) {
  HttpResponse out;
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return out;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    close(fd);
    return out;
  }
  const std::string request = absl::StrCat("GET ", path, " HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n");
  size_t sent = 0;
  while (sent < request.size()) {
    const ssize_t n = send(fd, request.data() + sent, request.size() - sent, 0);
    if (n <= 0) break;
    sent += static_cast<size_t>(n);
  }
  std::string all;
  char buf[8192];
  for (ssize_t n; (n = recv(fd, buf, sizeof(buf), 0)) > 0;) all.append(buf, static_cast<size_t>(n));
  close(fd);
  const size_t split = all.find("\r\n\r\n");
  if (split == std::string::npos || all.rfind("HTTP/1.", 0) != 0) return out;
  out.head = all.substr(0, split);
  out.body = all.substr(split + 4);
  out.status = std::atoi(out.head.c_str() + 9);
  return out;
}

class MetricsServiceTest : public testutil::TestWithTempDir {
 protected:
  void SetUp() override {
    config_ = LocalServerConfig();
    config_.metrics_port = 0;
    std::shared_ptr<grpc::Channel> channel;
    const absl::Status started = testutil::StartLocalServer(config_, {}, &server_, &channel);
    ASSERT_TRUE(started.ok()) << started;
    channel_ = channel;
    sessions_ = v1::SessionService::NewStub(channel);
    captures_ = v1::CaptureService::NewStub(channel);
    jobs_ = v1::CalibrationService::NewStub(channel);
  }

  MetricsText Scrape() {
    const HttpResponse r = HttpGet(server_->metrics_port(), "/metrics");
    EXPECT_EQ(r.status, 200) << r.head;
    EXPECT_THAT(r.head, HasSubstr("text/plain"));
    MetricsText t = ParseMetricsText(r.body);
    EXPECT_TRUE(t.errors.empty()) << t.errors.front();
    return t;
  }

  std::string NewSession() {
    grpc::ClientContext ctx;
    v1::CreateSessionRequest req;
    req.set_robot_model("rb5-850");
    v1::Session s;
    const grpc::Status st = sessions_->CreateSession(&ctx, req, &s);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return s.session_id();
  }

  grpc::Status Upload(const std::string& sid, int pose, const Scan& scan,
                      v1::UploadCaptureResponse* resp) {
    grpc::ClientContext ctx;
    std::unique_ptr<grpc::ClientWriter<v1::UploadCaptureRequest>> writer =
        captures_->UploadCapture(&ctx, resp);
    writer->Write(testutil::UploadHeader(sid, pose, scan.points));
    constexpr size_t kChunk = 64 << 10;
    for (size_t off = 0; off < scan.bytes.size(); off += kChunk) {
      v1::UploadCaptureRequest chunk;
      chunk.set_chunk(scan.bytes.substr(off, kChunk));
      if (!writer->Write(chunk)) break;
    }
    writer->WritesDone();
    return writer->Finish();
  }

  // A session with `poses` accepted measured captures of a simulated cell.
  std::string SessionWithPoses(int poses) {
    const std::string sid = NewSession();
    testutil::AddSimulatedMeasuredCaptures(*captures_, sid, poses, 5);
    return sid;
  }

  static std::map<std::string, std::string> Rpc(const std::string& service,
                                                const std::string& method,
                                                const std::string& code) {
    return {{"service", service}, {"method", method}, {"code", code}};
  }

  ServerConfig config_;
  std::unique_ptr<CalibServer> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::SessionService::Stub> sessions_;
  std::unique_ptr<v1::CaptureService::Stub> captures_;
  std::unique_ptr<v1::CalibrationService::Stub> jobs_;
};

TEST_F(MetricsServiceTest, ScrapeShowsExactlyTheCallsMade) {
  ASSERT_GT(server_->metrics_port(), 0);
  {  // NOT_FOUND, a known code
    grpc::ClientContext ctx;
    v1::GetSessionRequest req;
    req.set_session_id("s-999999");
    v1::Session s;
    EXPECT_EQ(sessions_->GetSession(&ctx, req, &s).error_code(), grpc::StatusCode::NOT_FOUND);
  }
  const std::string sid = NewSession();
  const Scan jig = JigScan(Eigen::Vector3d(0, 0, 700), 3);
  const Scan wall = JigScan(Eigen::Vector3d(0, 0, 700), 4, /*with_jig=*/false);
  ASSERT_GT(jig.points, 0);
  ASSERT_GT(wall.points, 0);
  v1::UploadCaptureResponse accepted;
  v1::UploadCaptureResponse rejected;
  v1::UploadCaptureResponse refused;
  ASSERT_TRUE(Upload(sid, 0, jig, &accepted).ok());
  ASSERT_TRUE(Upload(sid, 1, wall, &rejected).ok());
  EXPECT_EQ(accepted.capture().state(), v1::CAPTURE_STATE_ACCEPTED);
  ASSERT_EQ(rejected.capture().state(), v1::CAPTURE_STATE_REJECTED);
  EXPECT_THAT(rejected.capture().rejection_reason(), HasSubstr("no cube-corner jig found"));
  // Pose 0 again: refused after the header, before the server reads any chunk.
  EXPECT_EQ(Upload(sid, 0, jig, &refused).error_code(), grpc::StatusCode::ALREADY_EXISTS);
  {  // gRPC's own health service is counted too
    grpc::ClientContext ctx;
    grpc::health::v1::HealthCheckRequest req;
    grpc::health::v1::HealthCheckResponse resp;
    EXPECT_TRUE(grpc::health::v1::Health::NewStub(channel_)->Check(&ctx, req, &resp).ok());
  }

  const MetricsText t = Scrape();
  EXPECT_EQ(t.types.at("calib_rpc_handled_total"), "counter");
  const std::string kSessions = "calib.v1.SessionService";
  const std::string kCaptures = "calib.v1.CaptureService";
  EXPECT_EQ(t.Value("calib_rpc_handled_total", Rpc(kSessions, "GetSession", "NOT_FOUND")), 1);
  EXPECT_EQ(t.Value("calib_rpc_handled_total", Rpc(kSessions, "CreateSession", "OK")), 1);
  EXPECT_EQ(t.Value("calib_rpc_handled_total", Rpc(kCaptures, "UploadCapture", "OK")), 2);
  EXPECT_EQ(t.Value("calib_rpc_handled_total", Rpc(kCaptures, "UploadCapture", "ALREADY_EXISTS")),
            1);
  EXPECT_EQ(t.Value("calib_rpc_handled_total", Rpc("grpc.health.v1.Health", "Check", "OK")), 1);
  // Exactly those five label sets: no other call was made.
  EXPECT_EQ(t.All("calib_rpc_handled_total").size(), 5u);
  EXPECT_EQ(t.Value("calib_rpc_duration_seconds_count", Rpc(kCaptures, "UploadCapture", "OK")), 2);
  std::map<std::string, std::string> inf = Rpc(kSessions, "GetSession", "NOT_FOUND");
  inf["le"] = "+Inf";
  EXPECT_EQ(t.Value("calib_rpc_duration_seconds_bucket", inf), 1);

  EXPECT_EQ(t.Value("calib_upload_received_bytes_total"),
            static_cast<double>(jig.bytes.size() + wall.bytes.size()));
  EXPECT_EQ(t.Value("calib_upload_points_total"), static_cast<double>(jig.points + wall.points));
  EXPECT_EQ(t.Value("calib_captures_accepted_total", {{"source", "scan"}}), 1);
  EXPECT_EQ(t.Value("calib_captures_accepted_total", {{"source", "measured"}}), 0);
  EXPECT_EQ(t.Value("calib_captures_rejected_total", {{"reason", "no_jig"}}), 1);
  EXPECT_EQ(t.Value("calib_captures_rejected_total", {{"reason", "quality_gate"}}), 0);

  EXPECT_EQ(
      t.Value("calib_store_operation_duration_seconds_count", {{"operation", "create_capture"}}),
      2);
  EXPECT_EQ(
      t.Value("calib_store_operation_duration_seconds_count", {{"operation", "create_session"}}),
      1);
  EXPECT_EQ(
      t.Value("calib_store_errors_total", {{"operation", "get_session"}, {"code", "NOT_FOUND"}}),
      1);
  EXPECT_EQ(t.Value("calib_jobs_queued"), 0);
  EXPECT_EQ(t.Value("calib_jobs_running"), 0);

  // A method the server does not serve: never its name as a label value.
  grpc::GenericStub stub(channel_);
  grpc::CompletionQueue cq;
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  grpc::ByteBuffer request;
  auto call = stub.PrepareUnaryCall(&ctx, "/calib.v1.SessionService/NoSuchMethod", request, &cq);
  call->StartCall();
  grpc::ByteBuffer response;
  grpc::Status status;
  call->Finish(&response, &status, reinterpret_cast<void*>(1));
  void* tag = nullptr;
  bool ok = false;
  ASSERT_TRUE(cq.Next(&tag, &ok));
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNIMPLEMENTED);
  cq.Shutdown();
  while (cq.Next(&tag, &ok)) {
  }

  const MetricsText after = Scrape();
  for (const testutil::Sample& sample : after.All("calib_rpc_handled_total")) {
    EXPECT_NE(sample.labels.at("method"), "NoSuchMethod");
  }
  // gRPC runs the interceptors for it too: counted as unknown, one more label set.
  EXPECT_EQ(after.Value("calib_rpc_handled_total", Rpc("unknown", "unknown", "UNIMPLEMENTED")), 1);
  EXPECT_EQ(after.All("calib_rpc_handled_total").size(), 6u);
  EXPECT_EQ(RpcMethodLabels("/calib.v1.SessionService/NoSuchMethod"),
            std::make_pair(std::string("unknown"), std::string("unknown")));
  EXPECT_EQ(RpcMethodLabels("/calib.v1.SessionService/GetSession"),
            std::make_pair(std::string("calib.v1.SessionService"), std::string("GetSession")));
  EXPECT_EQ(RpcMethodLabels("/grpc.health.v1.Health/Check"),
            std::make_pair(std::string("grpc.health.v1.Health"), std::string("Check")));
  EXPECT_EQ(RpcMethodLabels("calib.v1.SessionService/GetSession").first, "unknown");
  EXPECT_EQ(RpcMethodLabels("/calib.v1.SessionService/GetSession/x").first, "unknown");
  EXPECT_EQ(RpcMethodLabels("").first, "unknown");

  // Any other path: 404.
  EXPECT_EQ(HttpGet(server_->metrics_port(), "/").status, 404);

  // A second calibd asking for this metrics port does not start (before its gRPC port).
  ServerConfig second = LocalServerConfig();
  second.metrics_port = server_->metrics_port();
  const std::string not_started = UnavailableStartMessage(second);
  EXPECT_THAT(not_started,
              HasSubstr(absl::StrCat("cannot serve metrics on 127.0.0.1:", second.metrics_port)));
  EXPECT_THAT(not_started, HasSubstr("--metrics-port"));
}

TEST_F(MetricsServiceTest, AFinishedJobIsCountedWithItsRunTime) {
  const std::string sid = SessionWithPoses(12);
  v1::SubmitCalibrationRequest req;
  req.set_session_id(sid);
  v1::Job job;
  {
    grpc::ClientContext ctx;
    const grpc::Status st = jobs_->SubmitCalibration(&ctx, req, &job);
    ASSERT_TRUE(st.ok()) << st.error_message();
  }
  {
    grpc::ClientContext ctx;
    ctx.set_deadline(absl::ToChronoTime(absl::Now() + kPatience));
    v1::WatchJobRequest watch;
    watch.set_job_id(job.job_id());
    auto stream = jobs_->WatchJob(&ctx, watch);
    v1::WatchJobResponse msg;
    while (stream->Read(&msg) && !msg.done()) {
    }
    ASSERT_TRUE(msg.done());
    ASSERT_EQ(msg.job().state(), v1::JOB_STATE_SUCCEEDED) << msg.job().error().message();
  }
  // The store commits the end before the metered store records it (same worker thread,
  // just after): wait for it, bounded.
  MetricsText t = Scrape();
  for (const absl::Time until = absl::Now() + kPatience;
       !t.Value("calib_jobs_finished_total", {{"outcome", "succeeded"}}) && absl::Now() < until;
       t = Scrape()) {
    absl::SleepFor(absl::Milliseconds(20));
  }
  EXPECT_EQ(t.Value("calib_jobs_finished_total", {{"outcome", "succeeded"}}), 1);
  EXPECT_EQ(t.Value("calib_job_duration_seconds_count", {{"outcome", "succeeded"}}), 1);
  EXPECT_EQ(t.All("calib_jobs_finished_total").size(), 1u);
  EXPECT_EQ(t.Value("calib_captures_accepted_total", {{"source", "measured"}}), 12);
  EXPECT_EQ(t.Value("calib_rpc_handled_total",
                    Rpc("calib.v1.CaptureService", "AddMeasuredCapture", "OK")),
            12);
  EXPECT_EQ(t.Value("calib_rpc_handled_total",
                    Rpc("calib.v1.CalibrationService", "SubmitCalibration", "OK")),
            1);
  EXPECT_EQ(t.Value("calib_jobs_queued"), 0);
  EXPECT_EQ(t.Value("calib_jobs_running"), 0);
}

class MetricsOffTest : public testutil::TestWithTempDir {};

TEST_F(MetricsOffTest, NoEndpointByDefault) {
  std::unique_ptr<CalibServer> server;
  std::shared_ptr<grpc::Channel> channel;
  const absl::Status started =
      testutil::StartLocalServer(LocalServerConfig(), {}, &server, &channel);
  ASSERT_TRUE(started.ok()) << started;
  EXPECT_EQ(server->metrics_port(), -1);
}

}  // namespace
}  // namespace calib::server
