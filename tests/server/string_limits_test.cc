// Untrusted strings through a real calibd (in process, loopback): length limits on every
// request, short error messages whatever the client sent, one log line per event, and
// List responses a default client can receive (issue 8, defect 7).
#include "server/string_limits.h"

#include <grpcpp/grpcpp.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "calib/v1/capture.grpc.pb.h"
#include "calib/v1/job.grpc.pb.h"
#include "calib/v1/robot.grpc.pb.h"
#include "calib/v1/session.grpc.pb.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/robot_registry.h"
#include "server/server.h"
#include "test_util.h"

namespace calib::server {
namespace {

namespace v1 = ::calib::v1;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::StartsWith;

// Every line calibd logs during a test starts with this, so a forged line shows.
constexpr char kLinePrefix[] = "@@ ";

class StringLimitsTest : public testutil::TestWithTempDir {
 protected:
  void SetUp() override {
    previous_logger_ = spdlog::default_logger();
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(log_);
    auto logger = std::make_shared<spdlog::logger>("string_limits_test", sink);
    logger->set_pattern(absl::StrCat(kLinePrefix, "%l %v"));
    logger->set_level(spdlog::level::debug);
    spdlog::set_default_logger(logger);

    // A default client: 4 MiB receive limit, 8 KiB metadata limit.
    const absl::Status started =
        testutil::StartLocalServer(LocalServerConfig(), {}, &server_, &channel_);
    ASSERT_TRUE(started.ok()) << started;
  }

  // A stub of `Service` on the test's one channel.
  template <typename Service>
  std::unique_ptr<typename Service::Stub> Stub() {
    return Service::NewStub(channel_);
  }

  // The status of the unary call `rpc` of `Service` with `req`.
  template <typename Service, typename Request, typename Response>
  grpc::Status Call(grpc::Status (Service::Stub::*rpc)(grpc::ClientContext*, const Request&,
                                                       Response*),
                    const Request& req) {
    grpc::ClientContext ctx;
    Response out;
    return (Stub<Service>().get()->*rpc)(&ctx, req, &out);
  }

  // A `Request` whose string field `field` (its mutable_ accessor) holds `value`.
  template <typename Request>
  static Request With(std::string* (Request::*field)(), const std::string& value) {
    Request req;
    *(req.*field)() = value;
    return req;
  }

  void TearDown() override {
    if (server_ != nullptr) server_->Shutdown(0);
    server_.reset();
    spdlog::set_default_logger(previous_logger_);
  }

  // The log so far, line by line.
  std::vector<std::string> LogLines() {
    spdlog::default_logger()->flush();
    return absl::StrSplit(log_.str(), '\n', absl::SkipEmpty());
  }

  grpc::Status CreateSession(const std::string& display_name, v1::Session* out) {
    v1::CreateSessionRequest req;
    req.set_robot_model("rb5-850");
    req.set_display_name(display_name);
    grpc::ClientContext ctx;
    return Stub<v1::SessionService>()->CreateSession(&ctx, req, out);
  }

  // A session and a following call on the same channel still work.
  void ExpectChannelUsable() {
    v1::Session s;
    const grpc::Status st = CreateSession("after", &s);
    EXPECT_TRUE(st.ok()) << st.error_code() << " " << st.error_message();
  }

  std::ostringstream log_;
  std::shared_ptr<spdlog::logger> previous_logger_;
  std::unique_ptr<CalibServer> server_;
  std::shared_ptr<grpc::Channel> channel_;
};

TEST_F(StringLimitsTest, ALongDisplayNameIsRefusedNamingTheFieldAndNothingIsStored) {
  v1::Session s;
  const grpc::Status st = CreateSession(std::string(1 << 20, 'n'), &s);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), AllOf(HasSubstr("CreateSessionRequest.display_name"),
                                        HasSubstr("limit of 256 bytes")));
  v1::ListSessionsResponse list;
  grpc::ClientContext ctx;
  ASSERT_TRUE(
      Stub<v1::SessionService>()->ListSessions(&ctx, v1::ListSessionsRequest(), &list).ok());
  EXPECT_EQ(list.sessions_size(), 0);
}

TEST_F(StringLimitsTest, ANineKilobyteIdGetsAShortAnswerAndTheChannelStaysUsable) {
  const std::string id(9 * 1024, 'i');
  std::vector<grpc::Status> answers;
  answers.push_back(Call<v1::SessionService>(&v1::SessionService::Stub::GetSession,
                                             With(&v1::GetSessionRequest::mutable_session_id, id)));
  answers.push_back(Call<v1::CalibrationService>(&v1::CalibrationService::Stub::GetJob,
                                                 With(&v1::GetJobRequest::mutable_job_id, id)));
  answers.push_back(Call<v1::CaptureService>(&v1::CaptureService::Stub::GetCapture,
                                             With(&v1::GetCaptureRequest::mutable_session_id, id)));
  answers.push_back(Call<v1::RobotService>(&v1::RobotService::Stub::GetRobotModel,
                                           With(&v1::GetRobotModelRequest::mutable_name, id)));
  {
    grpc::ClientContext ctx;
    v1::UploadCaptureResponse out;
    std::unique_ptr<grpc::ClientWriter<v1::UploadCaptureRequest>> w =
        Stub<v1::CaptureService>()->UploadCapture(&ctx, &out);
    v1::UploadCaptureRequest header;
    header.mutable_header()->set_session_id(id);
    w->Write(header);
    w->WritesDone();
    answers.push_back(w->Finish());
  }
  for (const grpc::Status& st : answers) {
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
    EXPECT_LT(st.error_message().size(), 1024u);
    EXPECT_THAT(st.error_message(), AllOf(HasSubstr("9216 bytes"), HasSubstr("limit of 128")));
  }
  EXPECT_THAT(answers.back().error_message(), HasSubstr("UploadCaptureRequest.header.session_id"));
  ExpectChannelUsable();
}

// The limits hold for every message of a client stream, not only its first: a second
// header over a limit, after a header that was accepted, ends the upload.
TEST_F(StringLimitsTest, AnUploadWhoseSecondMessageIsOverALimitIsRefusedAndStoresNothing) {
  v1::Session session;
  ASSERT_TRUE(CreateSession("stream", &session).ok());
  v1::UploadCaptureRequest header;
  v1::UploadCaptureHeader* h = header.mutable_header();
  h->set_session_id(session.session_id());
  h->set_pose_id(1);
  for (int j = 0; j < 6; ++j) h->add_joints_deg(10.0 * j);
  h->set_point_format(v1::POINT_FORMAT_XYZ_F32_LE);
  h->set_point_count(1000);
  v1::UploadCaptureRequest second = header;
  second.mutable_header()->set_session_id(std::string(9 * 1024, 'i'));

  grpc::ClientContext ctx;
  v1::UploadCaptureResponse out;
  std::unique_ptr<grpc::ClientWriter<v1::UploadCaptureRequest>> w =
      Stub<v1::CaptureService>()->UploadCapture(&ctx, &out);
  w->Write(header);
  w->Write(second);
  w->WritesDone();
  const grpc::Status st = w->Finish();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
  EXPECT_THAT(st.error_message(),
              AllOf(HasSubstr("UploadCaptureRequest.header.session_id is 9216 bytes"),
                    HasSubstr("limit of 128")));
  EXPECT_EQ(testutil::CaptureCount(*Stub<v1::CaptureService>(), session.session_id()), 0);
  ExpectChannelUsable();
}

TEST_F(StringLimitsTest, AnIdWithANewlineCannotForgeALogLine) {
  grpc::ClientContext ctx;
  v1::GetSessionRequest req;
  req.set_session_id("s-1\n@@ info rpc /calib.v1.SessionService/DeleteSession status=OK");
  v1::Session out;
  EXPECT_EQ(Stub<v1::SessionService>()->GetSession(&ctx, req, &out).error_code(),
            grpc::StatusCode::NOT_FOUND);
  server_->Shutdown(0);  // every line of the call is written

  int get_lines = 0;
  for (const std::string& line : LogLines()) {
    EXPECT_THAT(line, StartsWith(kLinePrefix));  // no line begins inside the id
    EXPECT_THAT(line, ::testing::Not(StartsWith("@@ info rpc /calib.v1.SessionService/Delete")));
    if (line.find("GetSession") != std::string::npos) ++get_lines;
  }
  EXPECT_EQ(get_lines, 1);
}

TEST_F(StringLimitsTest, AJobsErrorQuotingAClientStringIsOneLogLine) {
  v1::Session session;
  ASSERT_TRUE(CreateSession("log", &session).ok());
  for (int pose = 0; pose < 5; ++pose) {  // any apexes: the job fails on its options first
    v1::AddMeasuredCaptureRequest add;
    add.set_session_id(session.session_id());
    add.set_pose_id(pose);
    for (int j = 0; j < 6; ++j) add.add_joints_deg(10.0 * pose + j);
    add.mutable_apex_mm()->set_x(100.0 * pose);
    grpc::ClientContext ctx;
    v1::Capture capture;
    ASSERT_TRUE(Stub<v1::CaptureService>()->AddMeasuredCapture(&ctx, add, &capture).ok());
  }
  v1::SubmitCalibrationRequest submit;
  submit.set_session_id(session.session_id());
  submit.mutable_options()->add_pinned_parameters("zz\n@@ info job forged -> SUCCEEDED");
  v1::Job job;
  {
    grpc::ClientContext ctx;
    const grpc::Status st = Stub<v1::CalibrationService>()->SubmitCalibration(&ctx, submit, &job);
    ASSERT_TRUE(st.ok()) << st.error_message();
  }
  grpc::ClientContext ctx;
  ctx.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(60)));
  v1::WatchJobRequest watch;
  watch.set_job_id(job.job_id());
  std::unique_ptr<grpc::ClientReader<v1::WatchJobResponse>> stream =
      Stub<v1::CalibrationService>()->WatchJob(&ctx, watch);
  v1::WatchJobResponse msg;
  while (stream->Read(&msg) && !msg.done()) {
  }
  ASSERT_TRUE(msg.done());
  EXPECT_EQ(msg.job().state(), v1::JOB_STATE_FAILED);
  EXPECT_THAT(msg.job().error().message(), HasSubstr("zz"));
  server_->Shutdown(0);  // the runner logs the job's end after storing it: wait for it

  int failed_lines = 0;
  for (const std::string& line : LogLines()) {
    EXPECT_THAT(line, StartsWith(kLinePrefix));
    EXPECT_THAT(line, ::testing::Not(StartsWith("@@ info job forged")));
    if (line.find(absl::StrCat("job ", job.job_id(), " RUNNING -> FAILED")) != std::string::npos) {
      ++failed_lines;
    }
  }
  EXPECT_EQ(failed_lines, 1);
}

TEST_F(StringLimitsTest, FiveSessionsWithTheLongestDisplayNamesListForADefaultClient) {
  for (int i = 0; i < 5; ++i) {
    v1::Session s;
    ASSERT_TRUE(CreateSession(std::string(kLabelMaxBytes, static_cast<char>('a' + i)), &s).ok());
  }
  v1::Session s;
  EXPECT_EQ(CreateSession(std::string(kLabelMaxBytes + 1, 'z'), &s).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  v1::ListSessionsRequest req;
  req.set_page_size(1 << 30);  // clamped
  v1::ListSessionsResponse list;
  grpc::ClientContext ctx;
  const grpc::Status st = Stub<v1::SessionService>()->ListSessions(&ctx, req, &list);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(list.sessions_size(), 5);
  for (const v1::Session& session : list.sessions()) {
    EXPECT_EQ(session.display_name().size(), kLabelMaxBytes);
  }
}

std::string ModelText(const std::string& name) {
  return absl::StrCat("name: ", name,
                      "\nlinks:\n  - {a_mm: 0, alpha_deg: -90, d_mm: 169.2, theta_offset_deg: 0, "
                      "beta_deg: 0}\ntool_mm: [0, 0, -88]\n");
}

TEST_F(StringLimitsTest, ARobotModelNameFromTheModelFileIsLimitedToo) {
  v1::CreateRobotModelRequest req;
  req.set_model_text(ModelText(std::string(kIdMaxBytes + 1, 'm')));
  v1::RobotModel out;
  grpc::ClientContext ctx;
  const grpc::Status st = Stub<v1::RobotService>()->CreateRobotModel(&ctx, req, &out);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), AllOf(HasSubstr("129 bytes"), HasSubstr("limit of 128")));
  EXPECT_LT(st.error_message().size(), 1024u);
}

TEST_F(StringLimitsTest, RegisteredModelsAreCappedAndNotFoundStaysShort) {
  for (int i = 0; i < kMaxCustomRobotModels; ++i) {
    v1::CreateRobotModelRequest req;
    req.set_model_text(
        ModelText(absl::StrCat(std::string(kIdMaxBytes - 8, 'm'), "-", 1000000 + i)));
    v1::RobotModel out;
    grpc::ClientContext ctx;
    const grpc::Status st = Stub<v1::RobotService>()->CreateRobotModel(&ctx, req, &out);
    ASSERT_TRUE(st.ok()) << i << ": " << st.error_message();
  }
  {
    v1::CreateRobotModelRequest req;
    req.set_model_text(ModelText("one-too-many"));
    v1::RobotModel out;
    grpc::ClientContext ctx;
    const grpc::Status st = Stub<v1::RobotService>()->CreateRobotModel(&ctx, req, &out);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_THAT(st.error_message(), HasSubstr("limit is 256"));
  }
  v1::GetRobotModelRequest get;
  get.set_name("no-such-model");
  v1::RobotModel out;
  grpc::ClientContext ctx;
  const grpc::Status st = Stub<v1::RobotService>()->GetRobotModel(&ctx, get, &out);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_LT(st.error_message().size(), 2048u);
  EXPECT_THAT(st.error_message(), HasSubstr("and 251 more"));  // 3 presets + 256 - 8 named

  v1::ListRobotModelsResponse all;
  grpc::ClientContext list_ctx;
  ASSERT_TRUE(Stub<v1::RobotService>()
                  ->ListRobotModels(&list_ctx, v1::ListRobotModelsRequest(), &all)
                  .ok());
  EXPECT_EQ(all.robot_models_size(), 3 + kMaxCustomRobotModels);
}

}  // namespace
}  // namespace calib::server
