// The memory limits of calibd (issue 8 defect 6, docs/server.md "Limits"): the budget of
// upload bytes in flight, the idle-stream timeout, std::bad_alloc at the service boundary,
// gRPC's thread quota, and their configuration. In-process servers on loopback.
#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <new>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "absl/time/clock.h"
#include "calib/feature/apex.h"
#include "calib/v1/capture.grpc.pb.h"
#include "calib/v1/planning.grpc.pb.h"
#include "calib/v1/session.grpc.pb.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/config.h"
#include "server/ingest/upload_budget.h"
#include "server/server.h"
#include "test_util.h"

namespace calib::server {
namespace {

using ::testing::HasSubstr;
namespace v1 = ::calib::v1;

constexpr absl::Duration kPatience = absl::Seconds(60);

TEST(UploadBudget, ReservesUpToTheBudgetAndReleasesOnDestructionAndMove) {
  UploadBudget budget(1000);
  absl::StatusOr<UploadBudget::Reservation> a = budget.Reserve(600);
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_EQ(budget.in_flight_bytes(), 600);
  absl::StatusOr<UploadBudget::Reservation> b = budget.Reserve(401);
  ASSERT_EQ(b.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(b.status().message(), HasSubstr("retry later"));
  EXPECT_THAT(b.status().message(), HasSubstr("budget of 1000 bytes"));
  EXPECT_EQ(budget.in_flight_bytes(), 600) << "a refused reservation holds nothing";
  {
    absl::StatusOr<UploadBudget::Reservation> c = budget.Reserve(400);
    ASSERT_TRUE(c.ok()) << c.status();
    EXPECT_EQ(budget.in_flight_bytes(), 1000);
  }
  EXPECT_EQ(budget.in_flight_bytes(), 600);
  UploadBudget::Reservation moved = *std::move(a);
  EXPECT_EQ(budget.in_flight_bytes(), 600) << "a move transfers, it does not release";
  moved = UploadBudget::Reservation();
  EXPECT_EQ(budget.in_flight_bytes(), 0);
}

class LimitsTest : public testutil::TestWithTempDir {
 protected:
  static void SetUpTestSuite() { spdlog::set_level(spdlog::level::off); }

  LimitsTest() : scan_(testutil::JigScan(Eigen::Vector3d(0, 0, 700), 3)) {
    config_ = LocalServerConfig();
    // Budget: exactly one scan of scan_'s size (the largest scan allowed).
    config_.max_scan_points = scan_.points;
    config_.max_upload_bytes_in_flight = 12 * scan_.points;
    hooks_.on_upload_finished = [this](const absl::Status& s) {
      outcomes_.Add(s);
      events_.Add(s);
    };
    hooks_.on_upload_begun = [this] { events_.Add(absl::OkStatus()); };
  }

  void Start() {
    const absl::Status started = testutil::StartLocalServer(config_, hooks_, &server_, &channel_);
    ASSERT_TRUE(started.ok()) << started;
    captures_ = v1::CaptureService::NewStub(channel_);
    grpc::ClientContext ctx;
    v1::CreateSessionRequest req;
    req.set_robot_model("rb5-850");
    v1::Session session;
    const grpc::Status st =
        v1::SessionService::NewStub(channel_)->CreateSession(&ctx, req, &session);
    ASSERT_TRUE(st.ok()) << st.error_message();
    session_ = session.session_id();
  }

  // An upload stream: the header is sent at once; chunks by Send; Finish ends it.
  struct Stream {
    grpc::ClientContext ctx;
    v1::UploadCaptureResponse resp;
    std::unique_ptr<grpc::ClientWriter<v1::UploadCaptureRequest>> writer;
    bool Send(const std::string& bytes) {
      v1::UploadCaptureRequest m;
      m.set_chunk(bytes);
      return writer->Write(m);
    }
    grpc::Status Finish(bool writes_done = true) {
      if (writes_done) writer->WritesDone();
      return writer->Finish();
    }
  };
  // `backstop_s` > 0: the client's own deadline (set before the call starts).
  std::unique_ptr<Stream> Open(int pose, int64_t points, int backstop_s = 0) {
    auto s = std::make_unique<Stream>();
    if (backstop_s > 0) {
      s->ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(backstop_s));
    }
    s->writer = captures_->UploadCapture(&s->ctx, &s->resp);
    s->writer->Write(testutil::UploadHeader(session_, pose, points));
    return s;
  }
  grpc::Status UploadWhole(int pose) {
    std::unique_ptr<Stream> s = Open(pose, scan_.points);
    for (size_t off = 0; off < scan_.bytes.size(); off += 65536) {
      if (!s->Send(scan_.bytes.substr(off, 65536))) break;
    }
    return s->Finish();
  }
  int Captures() { return testutil::CaptureCount(*captures_, session_); }

  testutil::Scan scan_;
  ServerConfig config_;
  ServerHooks hooks_;
  testutil::UploadOutcomes outcomes_;
  // Begun (OK: a header accepted) and finished (the outcome) events, in order: an upload's
  // first event is its error when its header was refused, so such a test fails at once.
  testutil::UploadOutcomes events_;
  std::unique_ptr<CalibServer> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::CaptureService::Stub> captures_;
  std::string session_;
};

TEST_F(LimitsTest, AnUploadBeyondTheBudgetIsRefusedAtOnceAndTheBudgetComesBackOnEveryPath) {
  Start();
  // A holds the whole budget (its header declares one full scan) and sends nothing yet.
  std::unique_ptr<Stream> a = Open(0, scan_.points);
  ASSERT_TRUE(a->Send(scan_.bytes.substr(0, 1200)));
  const absl::Status first = events_.WaitFor(1, kPatience);
  ASSERT_TRUE(first.ok()) << "the server did not accept A's header: " << first;
  // B is refused right after its header: no chunk is read (WritesDone without any chunk
  // would otherwise be a point count mismatch).
  std::unique_ptr<Stream> b = Open(1, 100);
  const grpc::Status refused = b->Finish();
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << refused.error_message();
  EXPECT_THAT(refused.error_message(), HasSubstr("retry later"));
  EXPECT_THAT(refused.error_message(),
              HasSubstr(absl::StrCat("max_upload_bytes_in_flight budget of ", 12 * scan_.points)));
  // Cancel path: A goes away; its reservation is released.
  a->ctx.TryCancel();
  a->Finish(false);
  ASSERT_FALSE(outcomes_.WaitFor(2, kPatience).ok());  // 1: B refused, 2: A ended
  // Error path: a wrong chunk ends C; then success path: the whole scan, twice in a row
  // (each needs the whole budget, so each must have been released).
  std::unique_ptr<Stream> c = Open(2, scan_.points);
  c->Send(std::string(12 * scan_.points + 12, '\0'));
  EXPECT_EQ(c->Finish().error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  for (int pose : {3, 4}) {
    const grpc::Status ok = UploadWhole(pose);
    EXPECT_TRUE(ok.ok()) << pose << ": " << ok.error_message();
  }
  EXPECT_EQ(Captures(), 2);
}

TEST_F(LimitsTest, AnIdleStreamEndsWithDeadlineExceededStoresNothingAndReleasesTheBudget) {
  config_.upload_idle_timeout_seconds = 0.3;
  Start();
  // The client's own deadline (20 s) is only a backstop against a hang; its message and
  // the server-side outcome (CANCELLED) differ from the server's timeout.
  std::unique_ptr<Stream> idle = Open(0, scan_.points, 20);
  ASSERT_TRUE(idle->Send(scan_.bytes.substr(0, scan_.bytes.size() / 2)));
  // The client neither sends nor closes; the server ends the call.
  const grpc::Status st = idle->Finish(false);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_THAT(st.error_message(), HasSubstr("upload_idle_timeout_seconds"));
  const absl::Status server_side = outcomes_.WaitFor(1, kPatience);
  EXPECT_EQ(server_side.code(), absl::StatusCode::kDeadlineExceeded) << server_side;
  EXPECT_THAT(server_side.message(), HasSubstr("nothing was stored"));
  EXPECT_EQ(Captures(), 0);
  // The budget (one scan) is free again.
  const grpc::Status whole = UploadWhole(0);
  EXPECT_TRUE(whole.ok()) << whole.error_message();
}

TEST_F(LimitsTest, BadAllocInTheHandlerIsResourceExhaustedAndStoresNothing) {
  auto calls = std::make_shared<std::atomic<int>>(0);
  hooks_.estimate_apex = [calls](const cloud::PointCloud& cloud,
                                 const feature::ApexOptions& options) {
    if (calls->fetch_add(1) == 0) throw std::bad_alloc();
    return feature::EstimateApex(cloud, options);
  };
  Start();
  const grpc::Status st = UploadWhole(0);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << st.error_message();
  EXPECT_THAT(st.error_message(), HasSubstr("out of memory"));
  EXPECT_EQ(Captures(), 0);
  // The budget was released by the unwinding: the next upload (same pose) is stored.
  const grpc::Status again = UploadWhole(0);
  EXPECT_TRUE(again.ok()) << again.error_message();
  EXPECT_EQ(Captures(), 1);
}

// Every handler runs inside the allocation guard (server/handler.h), not only the two
// upload ones: GetSession and PlanPoses never had a guard of their own.
TEST_F(LimitsTest, BadAllocInAnyHandlerIsResourceExhaustedNamingTheMethod) {
  struct Seen {
    std::mutex mu;
    std::vector<std::string> methods;
  };
  auto seen = std::make_shared<Seen>();
  hooks_.on_call = [seen](const std::string& method) {
    {
      std::lock_guard<std::mutex> lock(seen->mu);
      seen->methods.push_back(method);
    }
    if (method == "GetSession" || method == "PlanPoses") throw std::bad_alloc();
  };
  Start();
  auto sessions = v1::SessionService::NewStub(channel_);
  v1::GetSessionRequest get;
  get.set_session_id(session_);
  v1::Session session;
  grpc::ClientContext get_ctx;
  const grpc::Status st = sessions->GetSession(&get_ctx, get, &session);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << st.error_message();
  EXPECT_THAT(st.error_message(), HasSubstr("GetSession: the server ran out of memory"));

  v1::PlanPosesResponse plan;
  grpc::ClientContext plan_ctx;
  const grpc::Status planned =
      v1::PlanningService::NewStub(channel_)->PlanPoses(&plan_ctx, v1::PlanPosesRequest(), &plan);
  EXPECT_EQ(planned.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << planned.error_message();
  EXPECT_THAT(planned.error_message(), HasSubstr("PlanPoses: the server ran out of memory"));

  // The server goes on: the session is there, the other handlers unaffected.
  v1::ListSessionsResponse list;
  grpc::ClientContext list_ctx;
  const grpc::Status listed = sessions->ListSessions(&list_ctx, v1::ListSessionsRequest(), &list);
  ASSERT_TRUE(listed.ok()) << listed.error_message();
  EXPECT_EQ(list.sessions_size(), 1);
  std::lock_guard<std::mutex> lock(seen->mu);
  EXPECT_THAT(seen->methods,
              ::testing::ElementsAre("CreateSession", "GetSession", "PlanPoses", "ListSessions"));
}

TEST_F(LimitsTest, CallsBeyondGrpcMaxThreadsAreRefused) {
  config_.grpc_max_threads = 2;
  config_.upload_idle_timeout_seconds = 2;  // ends the streams that were let in
  config_.max_upload_bytes_in_flight = 12 * 8 * scan_.points;
  Start();
  constexpr int kStreams = 6;
  std::vector<std::unique_ptr<Stream>> streams;
  for (int i = 0; i < kStreams; ++i) streams.push_back(Open(i, scan_.points, 30));
  std::vector<grpc::Status> results(kStreams);
  std::vector<std::thread> threads;
  for (int i = 0; i < kStreams; ++i) {
    threads.emplace_back([&, i] { results[i] = streams[i]->Finish(false); });
  }
  for (std::thread& t : threads) t.join();
  std::map<grpc::StatusCode, int> codes;
  for (const grpc::Status& s : results) ++codes[s.error_code()];
  EXPECT_GE(codes[grpc::StatusCode::RESOURCE_EXHAUSTED], 1) << "every stream got a thread";
  // How many streams get one of the 2 threads depends on when gRPC's pollers run (on a
  // loaded machine, none may): the ones let in end by the idle timeout, the rest are refused.
  EXPECT_EQ(
      codes[grpc::StatusCode::RESOURCE_EXHAUSTED] + codes[grpc::StatusCode::DEADLINE_EXCEEDED],
      kStreams);
  // Once they are over, the server serves again (gRPC hands the threads back shortly after
  // the streams end, so the first call may still be refused: bounded retry, 10 s).
  grpc::Status listed;
  for (int attempt = 0; attempt < 100; ++attempt) {
    grpc::ClientContext ctx;
    v1::ListCapturesRequest req;
    req.set_session_id(session_);
    v1::ListCapturesResponse resp;
    listed = captures_->ListCaptures(&ctx, req, &resp);
    if (listed.ok()) {
      EXPECT_EQ(resp.captures_size(), 0) << "a refused or timed-out upload was stored";
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(listed.ok()) << "the server does not serve again: " << listed.error_message();
}

std::optional<std::string> NoEnv(const std::string&) { return std::nullopt; }

TEST(LimitsConfig, DefaultsFitThePodAndEveryLimitHasAKeyAFlagAndAnEnvVar) {
  absl::StatusOr<ParsedCommandLine> d = ParseCommandLine({"calibd"}, NoEnv);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->config.max_upload_bytes_in_flight, int64_t{512} << 20);
  EXPECT_EQ(d->config.upload_idle_timeout_seconds, 30);
  EXPECT_EQ(d->config.grpc_memory_bytes, int64_t{256} << 20);
  EXPECT_EQ(d->config.grpc_max_threads, 64);
  // Budget + gRPC memory stay well under the 2 GiB pod limit of deploy/.
  EXPECT_LT(d->config.max_upload_bytes_in_flight + d->config.grpc_memory_bytes, int64_t{1} << 30);

  ServerConfig file;
  ASSERT_TRUE(ApplyConfigYaml("max_upload_bytes_in_flight: 100000000\n"
                              "upload_idle_timeout_seconds: 5.5\n"
                              "grpc_memory_bytes: 33554432\ngrpc_max_threads: 9\n",
                              "test.yaml", file)
                  .ok());
  EXPECT_EQ(file.max_upload_bytes_in_flight, 100'000'000);
  EXPECT_EQ(file.upload_idle_timeout_seconds, 5.5);
  EXPECT_EQ(file.grpc_memory_bytes, 33'554'432);
  EXPECT_EQ(file.grpc_max_threads, 9);

  const std::map<std::string, std::string> env = {
      {"CALIBD_MAX_UPLOAD_BYTES_IN_FLIGHT", "200000000"},
      {"CALIBD_UPLOAD_IDLE_TIMEOUT_SECONDS", "7"},
      {"CALIBD_GRPC_MEMORY_BYTES", "50000000"},
      {"CALIBD_GRPC_MAX_THREADS", "11"}};
  const EnvLookup fake = [&](const std::string& n) -> std::optional<std::string> {
    auto it = env.find(n);
    return it == env.end() ? std::nullopt : std::optional<std::string>(it->second);
  };
  absl::StatusOr<ParsedCommandLine> e = ParseCommandLine({"calibd"}, fake);
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_EQ(e->config.max_upload_bytes_in_flight, 200'000'000);
  EXPECT_EQ(e->config.upload_idle_timeout_seconds, 7);
  EXPECT_EQ(e->config.grpc_memory_bytes, 50'000'000);
  EXPECT_EQ(e->config.grpc_max_threads, 11);
  // Flags over env.
  absl::StatusOr<ParsedCommandLine> f = ParseCommandLine(
      {"calibd", "--max-upload-bytes-in-flight", "300000000", "--upload-idle-timeout-seconds", "8",
       "--grpc-memory-bytes", "60000000", "--grpc-max-threads", "12"},
      fake);
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_EQ(f->config.max_upload_bytes_in_flight, 300'000'000);
  EXPECT_EQ(f->config.upload_idle_timeout_seconds, 8);
  EXPECT_EQ(f->config.grpc_memory_bytes, 60'000'000);
  EXPECT_EQ(f->config.grpc_max_threads, 12);
}

TEST(LimitsConfig, OutOfRangeLimitsNameTheKey) {
  struct Bad {
    std::vector<std::string> args;
    std::string key;
  };
  const Bad bad[] = {
      // Below one scan of the default max_scan_points (5M points x 12 bytes).
      {{"--max-upload-bytes-in-flight", "59999999"}, "max_upload_bytes_in_flight"},
      {{"--max-upload-bytes-in-flight", "lots"}, "--max-upload-bytes-in-flight"},
      {{"--upload-idle-timeout-seconds", "0"}, "upload_idle_timeout_seconds"},
      {{"--grpc-memory-bytes", "1000"}, "grpc_memory_bytes"},
      {{"--grpc-max-threads", "1"}, "grpc_max_threads"},
  };
  for (const Bad& b : bad) {
    std::vector<std::string> args = {"calibd"};
    args.insert(args.end(), b.args.begin(), b.args.end());
    absl::StatusOr<ParsedCommandLine> p = ParseCommandLine(args, NoEnv);
    EXPECT_EQ(p.status().code(), absl::StatusCode::kInvalidArgument) << b.key;
    EXPECT_THAT(p.status().message(), HasSubstr(b.key));
  }
  EXPECT_TRUE(ParseCommandLine({"calibd", "--max-upload-bytes-in-flight", "60000000"}, NoEnv).ok());
}

}  // namespace
}  // namespace calib::server
