// calib::client::Client over a fake Connection (no server): chunking of uploads,
// pagination, Wait's reconnects, option validation.
#include "calib/client/client.h"

#include <gtest/gtest.h>

#include <cstring>
#include <deque>
#include <random>

#include "absl/strings/str_cat.h"

namespace calib::client {
namespace {

// A Connection that records what the client sends and answers from scripts.
class FakeConnection : public Connection {
 public:
  // Upload: every message the client produced.
  std::vector<v1::UploadCaptureRequest> upload_messages;
  // Pages returned by ListSessions, in order.
  std::vector<v1::ListSessionsResponse> session_pages;
  std::vector<std::string> session_page_tokens_seen;
  // WatchJob: one entry per call: the messages to stream, then the status to return.
  struct WatchScript {
    std::vector<v1::WatchJobResponse> messages;
    absl::Status status;
  };
  std::deque<WatchScript> watch_scripts;
  int watch_calls = 0;

  absl::StatusOr<v1::ListRobotModelsResponse> ListRobotModels(
      const v1::ListRobotModelsRequest&) override {
    return absl::UnimplementedError("fake");
  }
  absl::StatusOr<v1::RobotModel> GetRobotModel(const v1::GetRobotModelRequest&) override {
    return absl::UnimplementedError("fake");
  }
  absl::StatusOr<v1::RobotModel> CreateRobotModel(const v1::CreateRobotModelRequest&) override {
    return absl::UnimplementedError("fake");
  }
  absl::StatusOr<v1::Session> CreateSession(const v1::CreateSessionRequest& r) override {
    v1::Session s;
    s.set_session_id("s-1");
    s.set_robot_model(r.robot_model());
    return s;
  }
  absl::StatusOr<v1::Session> GetSession(const v1::GetSessionRequest& r) override {
    return absl::NotFoundError("session " + r.session_id() + " not found");
  }
  absl::StatusOr<v1::ListSessionsResponse> ListSessions(const v1::ListSessionsRequest& r) override {
    session_page_tokens_seen.push_back(r.page_token());
    const std::size_t page = session_page_tokens_seen.size() - 1;
    if (page >= session_pages.size()) return absl::InternalError("too many pages requested");
    return session_pages[page];
  }
  absl::Status DeleteSession(const v1::DeleteSessionRequest&) override { return absl::OkStatus(); }
  absl::StatusOr<v1::UploadCaptureResponse> UploadCapture(
      const std::function<bool(v1::UploadCaptureRequest&)>& next) override {
    v1::UploadCaptureRequest m;
    while (true) {
      m.Clear();
      if (!next(m)) break;
      upload_messages.push_back(m);
      if (upload_messages.size() > 100000) return absl::InternalError("runaway upload");
    }
    v1::UploadCaptureResponse response;
    response.mutable_capture()->set_pose_id(upload_messages.front().header().pose_id());
    response.mutable_capture()->set_state(v1::CAPTURE_STATE_ACCEPTED);
    return response;
  }
  absl::StatusOr<v1::Capture> AddMeasuredCapture(const v1::AddMeasuredCaptureRequest&) override {
    return absl::UnimplementedError("fake");
  }
  absl::StatusOr<v1::Capture> GetCapture(const v1::GetCaptureRequest&) override {
    return absl::UnimplementedError("fake");
  }
  absl::StatusOr<v1::ListCapturesResponse> ListCaptures(const v1::ListCapturesRequest&) override {
    return absl::UnimplementedError("fake");
  }
  absl::Status DeleteCapture(const v1::DeleteCaptureRequest&) override {
    return absl::UnimplementedError("fake");
  }
  absl::StatusOr<v1::Job> SubmitCalibration(const v1::SubmitCalibrationRequest&) override {
    return absl::UnimplementedError("fake");
  }
  absl::StatusOr<v1::Job> GetJob(const v1::GetJobRequest&) override {
    return absl::UnimplementedError("fake");
  }
  absl::StatusOr<v1::ListJobsResponse> ListJobs(const v1::ListJobsRequest&) override {
    return absl::UnimplementedError("fake");
  }
  absl::StatusOr<v1::Job> CancelJob(const v1::CancelJobRequest&) override {
    return absl::UnimplementedError("fake");
  }
  absl::Status WatchJob(const v1::WatchJobRequest&,
                        const std::function<bool(const v1::WatchJobResponse&)>& on) override {
    ++watch_calls;
    if (watch_scripts.empty()) return absl::InternalError("no watch script left");
    WatchScript script = watch_scripts.front();
    watch_scripts.pop_front();
    for (const auto& m : script.messages) {
      if (!on(m)) return absl::OkStatus();
    }
    return script.status;
  }
  absl::StatusOr<v1::CalibrationResult> GetJobResult(const v1::GetJobResultRequest&) override {
    return absl::UnimplementedError("fake");
  }
  absl::StatusOr<HealthState> CheckHealth(const std::string&) override {
    return HealthState::kServing;
  }
};

std::vector<float> RandomPoints(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-500.f, 500.f);
  std::vector<float> xyz(3 * n);
  for (float& v : xyz) v = u(rng);
  return xyz;
}

TEST(ClientUpload, HeaderFirstThenChunksThatReassembleToTheInput) {
  auto fake = std::make_shared<FakeConnection>();
  ConnectionOptions options;
  options.chunk_bytes = 1000;  // not a multiple of 12: points straddle chunks
  Client client(fake, options);
  const std::vector<float> xyz = RandomPoints(1234, 7);
  const std::vector<double> joints = {1, 2, 3, 4, 5, 6};
  absl::StatusOr<v1::Capture> capture = client.UploadCapture("s-1", 17, joints, xyz);
  ASSERT_TRUE(capture.ok()) << capture.status();
  ASSERT_GE(fake->upload_messages.size(), 2u);
  const v1::UploadCaptureRequest& first = fake->upload_messages.front();
  ASSERT_TRUE(first.has_header());
  EXPECT_EQ(first.header().session_id(), "s-1");
  EXPECT_EQ(first.header().pose_id(), 17);
  EXPECT_EQ(first.header().point_count(), 1234);
  EXPECT_EQ(first.header().point_format(), v1::POINT_FORMAT_XYZ_F32_LE);
  ASSERT_EQ(first.header().joints_deg_size(), 6);
  EXPECT_EQ(first.header().joints_deg(5), 6.0);

  std::string bytes;
  for (std::size_t i = 1; i < fake->upload_messages.size(); ++i) {
    const auto& m = fake->upload_messages[i];
    ASSERT_EQ(m.payload_case(), v1::UploadCaptureRequest::kChunk) << "message " << i;
    EXPECT_LE(m.chunk().size(), 1000u);
    EXPECT_GT(m.chunk().size(), 0u);
    bytes += m.chunk();
  }
  // 1234 points * 12 bytes = 14808 bytes = 14 full chunks + 808.
  EXPECT_EQ(fake->upload_messages.size(), 1u + 15u);
  ASSERT_EQ(bytes.size(), xyz.size() * sizeof(float));
  // Decode as little-endian float32 independently of the client's memcpy.
  for (std::size_t k = 0; k < xyz.size(); ++k) {
    std::uint32_t u = 0;
    for (int b = 3; b >= 0; --b) u = (u << 8) | static_cast<unsigned char>(bytes[4 * k + b]);
    float f;
    std::memcpy(&f, &u, 4);
    ASSERT_EQ(f, xyz[k]) << "float " << k;
  }
}

TEST(ClientUpload, RejectsBufferThatIsNotWholePoints) {
  auto fake = std::make_shared<FakeConnection>();
  Client client(fake);
  const std::vector<float> xyz(10, 1.0f);
  absl::StatusOr<v1::Capture> capture = client.UploadCapture("s-1", 0, {}, xyz);
  EXPECT_EQ(capture.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(capture.status().message().find("multiple of 3"), std::string::npos);
  EXPECT_TRUE(fake->upload_messages.empty()) << "nothing may be sent";
}

TEST(ClientUpload, MissingFileIsNotFoundBeforeAnythingIsSent) {
  auto fake = std::make_shared<FakeConnection>();
  Client client(fake);
  absl::StatusOr<v1::Capture> capture =
      client.UploadCaptureFile("s-1", 0, {}, "/nonexistent/scan.ply");
  EXPECT_EQ(capture.status().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(fake->upload_messages.empty());
}

TEST(ClientOptions, ValidateNamesTheField) {
  ConnectionOptions o;
  EXPECT_TRUE(o.Validate().ok());
  o.chunk_bytes = 0;
  EXPECT_NE(o.Validate().message().find("chunk_bytes"), std::string::npos);
  o.chunk_bytes = 8 * 1024 * 1024;
  EXPECT_NE(o.Validate().message().find("chunk_bytes"), std::string::npos);
  o = ConnectionOptions{};
  o.call_timeout = absl::ZeroDuration();
  EXPECT_NE(o.Validate().message().find("call_timeout"), std::string::npos);
  EXPECT_EQ(MakeConnection("", {}).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(ClientList, FollowsPageTokensToTheEnd) {
  auto fake = std::make_shared<FakeConnection>();
  fake->session_pages.resize(3);
  for (int p = 0; p < 3; ++p) {
    for (int i = 0; i < 2; ++i) {
      fake->session_pages[p].add_sessions()->set_session_id(absl::StrCat("s-", 2 * p + i));
    }
    if (p < 2) fake->session_pages[p].set_next_page_token(absl::StrCat("t", p + 1));
  }
  Client client(fake);
  absl::StatusOr<std::vector<v1::Session>> all = client.ListSessions();
  ASSERT_TRUE(all.ok()) << all.status();
  ASSERT_EQ(all->size(), 6u);
  EXPECT_EQ((*all)[5].session_id(), "s-5");
  EXPECT_EQ(fake->session_page_tokens_seen, (std::vector<std::string>{"", "t1", "t2"}));
}

TEST(ClientErrors, ServerStatusPassesThroughUnchanged) {
  auto fake = std::make_shared<FakeConnection>();
  Client client(fake);
  absl::StatusOr<v1::Session> s = client.GetSession("s-9");
  EXPECT_EQ(s.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(s.status().message(), "session s-9 not found");
}

v1::WatchJobResponse Progress(int iteration) {
  v1::WatchJobResponse m;
  m.mutable_progress()->set_state(v1::JOB_STATE_RUNNING);
  m.mutable_progress()->set_iteration(iteration);
  return m;
}

v1::WatchJobResponse Done() {
  v1::WatchJobResponse m;
  m.set_done(true);
  m.mutable_job()->set_job_id("j-1");
  m.mutable_job()->set_done(true);
  m.mutable_job()->set_state(v1::JOB_STATE_SUCCEEDED);
  return m;
}

TEST(ClientWait, ReconnectsAfterABrokenStreamAndReturnsTheFinalJob) {
  auto fake = std::make_shared<FakeConnection>();
  fake->watch_scripts.push_back({{Progress(1), Progress(2)}, absl::UnavailableError("restart")});
  fake->watch_scripts.push_back({{}, absl::UnavailableError("connection refused")});
  fake->watch_scripts.push_back({{Progress(3), Done()}, absl::OkStatus()});
  Client client(fake);
  std::vector<int> seen;
  WaitOptions wait;
  wait.retry_interval = absl::Milliseconds(1);
  absl::StatusOr<v1::Job> job = client.Wait(
      "j-1",
      [&](const v1::JobProgress& p) {
        seen.push_back(p.iteration());
        return true;
      },
      wait);
  ASSERT_TRUE(job.ok()) << job.status();
  EXPECT_EQ(job->state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(fake->watch_calls, 3);
  EXPECT_EQ(seen, (std::vector<int>{1, 2, 3, 0}));
}

TEST(ClientWait, DoesNotRetryAnApplicationError) {
  auto fake = std::make_shared<FakeConnection>();
  fake->watch_scripts.push_back({{}, absl::NotFoundError("job j-9 not found")});
  Client client(fake);
  absl::StatusOr<v1::Job> job = client.Wait("j-9");
  EXPECT_EQ(job.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(fake->watch_calls, 1);
}

TEST(ClientWait, GivesUpAtTheTimeoutWithDeadlineExceeded) {
  auto fake = std::make_shared<FakeConnection>();
  for (int i = 0; i < 1000; ++i)
    fake->watch_scripts.push_back({{}, absl::UnavailableError("down")});
  Client client(fake);
  WaitOptions wait;
  wait.timeout = absl::Milliseconds(50);
  wait.retry_interval = absl::Milliseconds(10);
  absl::StatusOr<v1::Job> job = client.Wait("j-1", {}, wait);
  EXPECT_EQ(job.status().code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_NE(job.status().message().find("down"), std::string::npos);
  EXPECT_GE(fake->watch_calls, 2);
}

TEST(ClientWatch, StoppingEarlyIsCancelledAndDoesNotRetry) {
  auto fake = std::make_shared<FakeConnection>();
  fake->watch_scripts.push_back({{Progress(1), Progress(2), Done()}, absl::OkStatus()});
  Client client(fake);
  absl::StatusOr<v1::Job> job =
      client.Wait("j-1", [](const v1::JobProgress& p) { return p.iteration() < 2; });
  EXPECT_EQ(job.status().code(), absl::StatusCode::kCancelled);
  EXPECT_EQ(fake->watch_calls, 1);
}

TEST(ClientNames, EnumNamesAreShortAndLowerCase) {
  EXPECT_EQ(CaptureStateName(v1::CAPTURE_STATE_REJECTED), "rejected");
  EXPECT_EQ(JobStateName(v1::JOB_STATE_SUCCEEDED), "succeeded");
  EXPECT_STREQ(HealthStateName(HealthState::kServing), "SERVING");
}

}  // namespace
}  // namespace calib::client
