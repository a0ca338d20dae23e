// calib::client::Client over a mock Connection (no server): chunking of uploads,
// pagination, Wait's reconnects and deadline, option validation.
#include "calib/client/client.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "absl/strings/str_cat.h"
#include "mock_connection.h"

namespace calib::client {
namespace {

using ::testing::_;
using ::testing::AllOf;
using ::testing::InSequence;
using ::testing::Property;
using ::testing::Return;
using ::testing::StrictMock;

std::shared_ptr<StrictMock<MockConnection>> NewMock() {
  return std::make_shared<StrictMock<MockConnection>>();
}

std::vector<float> RandomPoints(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-500.f, 500.f);
  std::vector<float> xyz(3 * n);
  for (float& v : xyz) v = u(rng);
  return xyz;
}

TEST(ClientUpload, HeaderFirstThenChunksThatReassembleToTheInput) {
  auto mock = NewMock();
  std::vector<v1::UploadCaptureRequest> sent;
  EXPECT_CALL(*mock, UploadCapture(_)).WillOnce(RecordUpload(&sent));
  ConnectionOptions options;
  options.chunk_bytes = 1000;  // not a multiple of 12: points straddle chunks
  Client client(mock, options);
  const std::vector<float> xyz = RandomPoints(1234, 7);
  const std::vector<double> joints = {1, 2, 3, 4, 5, 6};
  absl::StatusOr<v1::Capture> capture = client.UploadCapture("s-1", 17, joints, xyz);
  ASSERT_TRUE(capture.ok()) << capture.status();
  ASSERT_GE(sent.size(), 2u);
  const v1::UploadCaptureRequest& first = sent.front();
  ASSERT_TRUE(first.has_header());
  EXPECT_EQ(first.header().session_id(), "s-1");
  EXPECT_EQ(first.header().pose_id(), 17);
  EXPECT_EQ(first.header().point_count(), 1234);
  EXPECT_EQ(first.header().point_format(), v1::POINT_FORMAT_XYZ_F32_LE);
  ASSERT_EQ(first.header().joints_deg_size(), 6);
  EXPECT_EQ(first.header().joints_deg(5), 6.0);

  std::string bytes;
  for (std::size_t i = 1; i < sent.size(); ++i) {
    const auto& m = sent[i];
    ASSERT_EQ(m.payload_case(), v1::UploadCaptureRequest::kChunk) << "message " << i;
    EXPECT_LE(m.chunk().size(), 1000u);
    EXPECT_GT(m.chunk().size(), 0u);
    bytes += m.chunk();
  }
  // 1234 points * 12 bytes = 14808 bytes = 14 full chunks + 808.
  EXPECT_EQ(sent.size(), 1u + 15u);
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
  auto mock = NewMock();  // strict: any upload call fails the test
  Client client(mock);
  const std::vector<float> xyz(10, 1.0f);
  absl::StatusOr<v1::Capture> capture = client.UploadCapture("s-1", 0, {}, xyz);
  EXPECT_EQ(capture.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(capture.status().message().find("multiple of 3"), std::string::npos);
}

TEST(ClientUpload, MissingFileIsNotFoundBeforeAnythingIsSent) {
  auto mock = NewMock();  // strict: nothing may be sent
  Client client(mock);
  absl::StatusOr<v1::Capture> capture =
      client.UploadCaptureFile("s-1", 0, {}, "/nonexistent/scan.ply");
  EXPECT_EQ(capture.status().code(), absl::StatusCode::kNotFound);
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

TEST(ClientOptions, SecurityAndKeepaliveFieldsAreValidated) {
  ConnectionOptions o;
  EXPECT_FALSE(o.tls());
  o.token = "abc\nforged: header";
  EXPECT_NE(o.Validate().message().find("token"), std::string::npos);
  o.token = "with space";
  EXPECT_EQ(o.Validate().code(), absl::StatusCode::kInvalidArgument);
  o.token = "0123abcdef-_.~+/=";
  EXPECT_TRUE(o.Validate().ok()) << o.Validate();
  o.tls_client_cert_file = "client.pem";
  EXPECT_NE(o.Validate().message().find("tls_client_key_file"), std::string::npos);
  EXPECT_TRUE(o.tls());
  o = ConnectionOptions{};
  o.tls_ca_pem = "-----BEGIN CERTIFICATE-----";
  EXPECT_TRUE(o.tls());
  o = ConnectionOptions{};
  o.keepalive_time = absl::Seconds(1);  // calibd would answer with GOAWAY (too many pings)
  EXPECT_NE(o.Validate().message().find("keepalive_time"), std::string::npos);
  o = ConnectionOptions{};
  o.keepalive_timeout = absl::ZeroDuration();
  EXPECT_NE(o.Validate().message().find("keepalive_timeout"), std::string::npos);
  o = ConnectionOptions{};
  o.tls_ca_file = "/nonexistent/ca.pem";
  EXPECT_EQ(MakeConnection("127.0.0.1:1", o).status().code(), absl::StatusCode::kNotFound);
}

// A request matcher: the page token and size the client asked with.
template <typename Request>
auto Page(const std::string& token) {
  return AllOf(Property(&Request::page_token, token), Property(&Request::page_size, 1000));
}

TEST(ClientList, FollowsPageTokensToTheEnd) {
  auto mock = NewMock();
  std::vector<v1::ListSessionsResponse> pages(3);
  for (int p = 0; p < 3; ++p) {
    for (int i = 0; i < 2; ++i) {
      pages[p].add_sessions()->set_session_id(absl::StrCat("s-", 2 * p + i));
    }
    if (p < 2) pages[p].set_next_page_token(absl::StrCat("t", p + 1));
  }
  {
    InSequence in_order;
    EXPECT_CALL(*mock, ListSessions(Page<v1::ListSessionsRequest>(""))).WillOnce(Return(pages[0]));
    EXPECT_CALL(*mock, ListSessions(Page<v1::ListSessionsRequest>("t1")))
        .WillOnce(Return(pages[1]));
    EXPECT_CALL(*mock, ListSessions(Page<v1::ListSessionsRequest>("t2")))
        .WillOnce(Return(pages[2]));
  }
  Client client(mock);
  absl::StatusOr<std::vector<v1::Session>> all = client.ListSessions();
  ASSERT_TRUE(all.ok()) << all.status();
  ASSERT_EQ(all->size(), 6u);
  for (int i = 0; i < 6; ++i) EXPECT_EQ((*all)[i].session_id(), absl::StrCat("s-", i));
}

TEST(ClientList, CapturesKeepTheSessionFilterOnEveryPage) {
  auto mock = NewMock();
  v1::ListCapturesResponse first, last;
  first.add_captures()->set_pose_id(0);
  first.add_captures()->set_pose_id(1);
  first.set_next_page_token("t1");
  last.add_captures()->set_pose_id(2);
  auto session = Property(&v1::ListCapturesRequest::session_id, "s-7");
  {
    InSequence in_order;
    EXPECT_CALL(*mock, ListCaptures(AllOf(session, Page<v1::ListCapturesRequest>(""))))
        .WillOnce(Return(first));
    EXPECT_CALL(*mock, ListCaptures(AllOf(session, Page<v1::ListCapturesRequest>("t1"))))
        .WillOnce(Return(last));
  }
  Client client(mock);
  absl::StatusOr<std::vector<v1::Capture>> all = client.ListCaptures("s-7");
  ASSERT_TRUE(all.ok()) << all.status();
  ASSERT_EQ(all->size(), 3u);
  EXPECT_EQ((*all)[2].pose_id(), 2);
}

TEST(ClientList, JobsErrorOfALaterPageIsReturned) {
  auto mock = NewMock();
  v1::ListJobsResponse first;
  first.add_jobs()->set_job_id("j-1");
  first.set_next_page_token("t1");
  auto session = Property(&v1::ListJobsRequest::session_id, "s-3");
  {
    InSequence in_order;
    EXPECT_CALL(*mock, ListJobs(AllOf(session, Page<v1::ListJobsRequest>(""))))
        .WillOnce(Return(first));
    EXPECT_CALL(*mock, ListJobs(AllOf(session, Page<v1::ListJobsRequest>("t1"))))
        .WillOnce(Return(absl::UnavailableError("server went away")));
  }
  Client client(mock);
  absl::StatusOr<std::vector<v1::Job>> all = client.ListJobs("s-3");
  EXPECT_EQ(all.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(all.status().message(), "server went away");
}

TEST(ClientErrors, ServerStatusPassesThroughUnchanged) {
  auto mock = NewMock();
  EXPECT_CALL(*mock, GetSession(Property(&v1::GetSessionRequest::session_id, "s-9")))
      .WillOnce(Return(absl::NotFoundError("session s-9 not found")));
  Client client(mock);
  absl::StatusOr<v1::Session> s = client.GetSession("s-9");
  EXPECT_EQ(s.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(s.status().message(), "session s-9 not found");
}

TEST(ClientReport, AsksForTheJobAndReturnsThePageAsIs) {
  auto mock = NewMock();
  v1::JobReport page;
  page.set_job_id("j-4");
  page.set_content_type("text/html; charset=utf-8");
  page.set_content("<!DOCTYPE html><p>report</p>");
  page.set_file_name("report-j-4.html");
  EXPECT_CALL(*mock, GetJobReport(Property(&v1::GetJobReportRequest::job_id, "j-4")))
      .WillOnce(Return(page));
  EXPECT_CALL(*mock, GetJobReport(Property(&v1::GetJobReportRequest::job_id, "j-5")))
      .WillOnce(Return(absl::FailedPreconditionError("job 'j-5' is RUNNING")));
  Client client(mock);
  absl::StatusOr<v1::JobReport> got = client.GetReport("j-4");
  ASSERT_TRUE(got.ok()) << got.status();
  EXPECT_EQ(got->SerializeAsString(), page.SerializeAsString());
  absl::StatusOr<v1::JobReport> running = client.GetReport("j-5");
  EXPECT_EQ(running.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(running.status().message(), "job 'j-5' is RUNNING");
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
  auto mock = NewMock();
  EXPECT_CALL(*mock, WatchJob(Property(&v1::WatchJobRequest::job_id, "j-1"), _, _))
      .WillOnce(StreamThen({Progress(1), Progress(2)}, absl::UnavailableError("restart")))
      .WillOnce(StreamThen({}, absl::UnavailableError("connection refused")))
      .WillOnce(StreamThen({Progress(3), Done()}, absl::OkStatus()));
  Client client(mock);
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
  EXPECT_EQ(seen, (std::vector<int>{1, 2, 3, 0}));
}

TEST(ClientWait, DoesNotRetryAnApplicationError) {
  auto mock = NewMock();
  EXPECT_CALL(*mock, WatchJob(_, _, _))
      .WillOnce(StreamThen({}, absl::NotFoundError("job j-9 not found")));
  Client client(mock);
  absl::StatusOr<v1::Job> job = client.Wait("j-9");
  EXPECT_EQ(job.status().code(), absl::StatusCode::kNotFound);
}

TEST(ClientWait, GivesUpAtTheTimeoutWithDeadlineExceeded) {
  auto mock = NewMock();
  int calls = 0;
  EXPECT_CALL(*mock, WatchJob(_, _, _))
      .WillRepeatedly([&](const auto& request, auto deadline, const auto& on_message) {
        ++calls;
        return StreamThen({}, absl::UnavailableError("down"))(request, deadline, on_message);
      });
  Client client(mock);
  WaitOptions wait;
  wait.timeout = absl::Milliseconds(50);
  wait.retry_interval = absl::Milliseconds(10);
  absl::StatusOr<v1::Job> job = client.Wait("j-1", {}, wait);
  EXPECT_EQ(job.status().code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_NE(job.status().message().find("down"), std::string::npos);
  EXPECT_GE(calls, 2);
}

// A stream that stays silent (a job that never finishes, a server that never answers)
// must not outlive the wait: each stream gets the wait's deadline, and a stream ended by
// it gives the wait's DEADLINE_EXCEEDED, not a retry.
TEST(ClientWait, EachStreamEndsAtTheWaitsDeadline) {
  auto mock = NewMock();
  const absl::Time start = absl::Now();
  absl::Time stream_deadline = absl::InfiniteFuture();
  EXPECT_CALL(*mock, WatchJob(_, _, _))
      .WillOnce([&](const v1::WatchJobRequest&, absl::Time deadline, const auto&) {
        stream_deadline = deadline;
        // What a real stream does at its deadline, without waiting for it.
        return absl::DeadlineExceededError("Deadline Exceeded");
      });
  Client client(mock);
  WaitOptions wait;
  wait.timeout = absl::ZeroDuration();  // the deadline has passed when the stream returns
  absl::StatusOr<v1::Job> job = client.Wait("j-1", {}, wait);
  EXPECT_EQ(job.status().code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_NE(job.status().message().find("job j-1 not done within"), std::string::npos)
      << job.status();
  EXPECT_GE(stream_deadline, start);
  EXPECT_LE(stream_deadline, absl::Now()) << "the stream's deadline is not the wait's";

  // Watch alone has no deadline.
  EXPECT_CALL(*mock, WatchJob(_, absl::InfiniteFuture(), _))
      .WillOnce(StreamThen({Done()}, absl::OkStatus()));
  EXPECT_TRUE(client.Watch("j-1", {}).ok());
}

TEST(ClientWatch, StoppingEarlyIsCancelledAndDoesNotRetry) {
  auto mock = NewMock();
  EXPECT_CALL(*mock, WatchJob(_, _, _))
      .WillOnce(StreamThen({Progress(1), Progress(2), Done()}, absl::OkStatus()));
  Client client(mock);
  absl::StatusOr<v1::Job> job =
      client.Wait("j-1", [](const v1::JobProgress& p) { return p.iteration() < 2; });
  EXPECT_EQ(job.status().code(), absl::StatusCode::kCancelled);
}

// Wait decides on status codes, never on message text (issue 8 defect 5): a CANCELLED
// stream from the server is retried whatever its message says, even the words the client
// uses for a caller that stopped watching.
TEST(ClientWait, RetriesAServerCancelledStreamWhateverItsMessage) {
  auto mock = NewMock();
  {
    InSequence order;
    EXPECT_CALL(*mock, WatchJob(_, _, _))
        .WillOnce(StreamThen({Progress(1)},
                             absl::CancelledError("stopped watching: the server is draining")));
    EXPECT_CALL(*mock, WatchJob(_, _, _)).WillOnce(StreamThen({Done()}, absl::OkStatus()));
  }
  Client client(mock);
  WaitOptions wait;
  wait.retry_interval = absl::Milliseconds(1);
  absl::StatusOr<v1::Job> job = client.Wait("j-1", {}, wait);
  EXPECT_TRUE(job.ok()) << job.status();
}

// Authentication and permission errors are final: retrying cannot fix a token.
TEST(ClientWait, DoesNotRetryUnauthenticatedOrPermissionDenied) {
  for (const absl::Status& refusal :
       {absl::UnauthenticatedError("needs a token"), absl::PermissionDeniedError("role cell")}) {
    auto mock = NewMock();
    EXPECT_CALL(*mock, WatchJob(_, _, _)).WillOnce(Return(refusal));
    Client client(mock);
    EXPECT_EQ(client.Wait("j-1").status(), refusal);
  }
}

TEST(ClientNames, EnumNamesAreShortAndLowerCase) {
  EXPECT_EQ(CaptureStateName(v1::CAPTURE_STATE_REJECTED), "rejected");
  EXPECT_EQ(JobStateName(v1::JOB_STATE_SUCCEEDED), "succeeded");
  EXPECT_STREQ(HealthStateName(HealthState::kServing), "SERVING");
  EXPECT_STREQ(HealthStateName(HealthState::kNotServing), "NOT_SERVING");
  EXPECT_STREQ(HealthStateName(HealthState::kServiceUnknown), "SERVICE_UNKNOWN");
  EXPECT_STREQ(HealthStateName(HealthState::kUnknown), "UNKNOWN");
}

}  // namespace
}  // namespace calib::client
