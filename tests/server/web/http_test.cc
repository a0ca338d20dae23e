// The web view of a running calibd over real sockets (httplib::Client): the pages and the
// report as the gRPC port serves it, 401/403 with tokens, HTTPS with the gRPC port's
// certificate (made at test time), mutual TLS, and a clean stop.
#include <gmock/gmock.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "absl/strings/str_cat.h"
#include "calib/storage/store.h"
#include "calib/v1/job.grpc.pb.h"
#include "server/server.h"
#include "tests/client/test_pki.h"
#include "tests/server/test_util.h"
#include "web_test_util.h"

// Last: after Eigen (test_util.h), which does not compile after it.
#include <httplib.h>

namespace calib::server {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using testutil::WithoutTimes;

constexpr char kHostile[] = "<script>alert(1)</script>";
constexpr char kHostileEscaped[] = "&lt;script&gt;alert(1)&lt;/script&gt;";

class WebHttpTest : public testutil::TestWithTempDir {
 protected:
  // A session named kHostile with a measured capture and a FAILED job, written into the
  // data directory before calibd opens it.
  void SetUp() override {
    std::filesystem::create_directories(TempPath("data"));
    std::unique_ptr<storage::Store> store = testutil::OpenStore(TempPath("data") + "/calib.db");
    ASSERT_NE(store, nullptr);
    session_id_ = testutil::CreateRb5Session(*store, kHostile);
    ASSERT_FALSE(session_id_.empty());
    storage::JobRecord j;
    j.session_id = session_id_;
    j.display_name = "failed one";
    job_id_ = testutil::CreateJob(*store, j);
    ASSERT_FALSE(job_id_.empty());
    ASSERT_TRUE(store->StartJob(job_id_).ok());
    ASSERT_TRUE(store
                    ->FinishJob(job_id_, storage::JobState::kFailed,
                                absl::FailedPreconditionError("only 0 accepted captures"),
                                std::nullopt)
                    .ok());
  }

  ServerConfig WebConfig() const {
    ServerConfig config = LocalServerConfig();
    config.http_port = 0;
    return config;
  }

  std::string session_id_;
  std::string job_id_;
};

TEST_F(WebHttpTest, ServesThePagesAndTheSameReportAsTheGrpcPort) {
  std::unique_ptr<CalibServer> server;
  std::shared_ptr<grpc::Channel> channel;
  ASSERT_TRUE(testutil::StartLocalServer(WebConfig(), {}, &server, &channel).ok());
  ASSERT_GT(server->http_port(), 0);
  EXPECT_EQ(server->http_url(), absl::StrCat("http://127.0.0.1:", server->http_port()));
  httplib::Client http("127.0.0.1", server->http_port());

  httplib::Result sessions = http.Get("/sessions");
  ASSERT_TRUE(sessions) << httplib::to_string(sessions.error());
  EXPECT_EQ(sessions->status, 200);
  EXPECT_EQ(sessions->get_header_value("Content-Type"), "text/html; charset=utf-8");
  EXPECT_EQ(sessions->get_header_value("Cache-Control"), "no-store");
  EXPECT_THAT(sessions->body, HasSubstr(kHostileEscaped));
  EXPECT_THAT(sessions->body, Not(HasSubstr(kHostile)));
  EXPECT_THAT(sessions->body, HasSubstr(absl::StrCat("href=\"/sessions/", session_id_, "\"")));

  httplib::Result root = http.Get("/");
  ASSERT_TRUE(root);
  EXPECT_EQ(root->status, 302);
  EXPECT_EQ(root->get_header_value("Location"), "/sessions");

  httplib::Result session = http.Get(absl::StrCat("/sessions/", session_id_));
  ASSERT_TRUE(session);
  EXPECT_EQ(session->status, 200);
  EXPECT_THAT(session->body, HasSubstr("No captures yet."));

  httplib::Result jobs = http.Get("/api/jobs");
  ASSERT_TRUE(jobs);
  EXPECT_EQ(jobs->get_header_value("Content-Type"), "application/json");
  const nlohmann::json parsed = nlohmann::json::parse(jobs->body);
  ASSERT_EQ(parsed["jobs"].size(), 1u);
  EXPECT_EQ(parsed["jobs"][0]["state"], "FAILED");

  // The report over HTTP is byte for byte the one GetJobReport returns.
  httplib::Result report = http.Get(absl::StrCat("/jobs/", job_id_, "/report"));
  ASSERT_TRUE(report);
  EXPECT_EQ(report->status, 200);
  auto stub = calib::v1::CalibrationService::NewStub(channel);
  grpc::ClientContext ctx;
  calib::v1::GetJobReportRequest req;
  req.set_job_id(job_id_);
  calib::v1::JobReport grpc_report;
  ASSERT_TRUE(stub->GetJobReport(&ctx, req, &grpc_report).ok());
  EXPECT_EQ(WithoutTimes(report->body), WithoutTimes(grpc_report.content()));
  EXPECT_THAT(report->body, HasSubstr("only 0 accepted captures"));

  httplib::Result missing = http.Get("/jobs/j-999999");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
  httplib::Result post = http.Post("/sessions", "x", "text/plain");
  ASSERT_TRUE(post);
  EXPECT_EQ(post->status, 405);

  // Stopping calibd stops the web view: its port refuses connections afterwards.
  const int port = server->http_port();
  server->Shutdown(0);
  httplib::Client after("127.0.0.1", port);
  after.set_connection_timeout(2, 0);
  EXPECT_FALSE(after.Get("/sessions"));
}

TEST_F(WebHttpTest, OffByDefault) {
  std::unique_ptr<CalibServer> server;
  std::shared_ptr<grpc::Channel> channel;
  ASSERT_TRUE(testutil::StartLocalServer(LocalServerConfig(), {}, &server, &channel).ok());
  EXPECT_EQ(server->http_port(), -1);
  EXPECT_EQ(server->http_url(), "");
}

TEST_F(WebHttpTest, TokensAreRequiredAndACellTokenIsRefused) {
  ServerConfig config = WebConfig();
  config.auth_tokens_file = TempPath("tokens.yaml");
  {
    std::ofstream(config.auth_tokens_file)
        << testutil::TokensYaml({testutil::kEngineerToken, testutil::kCellToken});
  }
  absl::StatusOr<std::unique_ptr<CalibServer>> server = CalibServer::Start(config);
  ASSERT_TRUE(server.ok()) << server.status();
  httplib::Client http("127.0.0.1", (*server)->http_port());

  httplib::Result none = http.Get("/sessions");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 401);
  EXPECT_EQ(none->get_header_value("WWW-Authenticate"), "Bearer realm=\"calibd\"");
  httplib::Result wrong = http.Get("/jobs", {{"Authorization", "Bearer nope"}});
  ASSERT_TRUE(wrong);
  EXPECT_EQ(wrong->status, 401);
  httplib::Result cell = http.Get("/jobs", {{"Authorization", "Bearer cell-secret-2"}});
  ASSERT_TRUE(cell);
  EXPECT_EQ(cell->status, 403);
  httplib::Result eng = http.Get("/jobs", {{"Authorization", "Bearer engineer-secret-1"}});
  ASSERT_TRUE(eng);
  EXPECT_EQ(eng->status, 200);
  EXPECT_THAT(eng->body, HasSubstr(job_id_));
  // The browser way: ?token= once, then the cookie.
  httplib::Result login = http.Get("/jobs?token=engineer-secret-1");
  ASSERT_TRUE(login);
  EXPECT_EQ(login->status, 303);
  EXPECT_EQ(login->get_header_value("Location"), "/jobs");
  EXPECT_THAT(login->get_header_value("Set-Cookie"), HasSubstr("HttpOnly"));
  httplib::Result cookie = http.Get("/jobs", {{"Cookie", "calib_token=engineer-secret-1"}});
  ASSERT_TRUE(cookie);
  EXPECT_EQ(cookie->status, 200);
}

class WebHttpsTest : public WebHttpTest {
 protected:
  void SetUp() override {
    WebHttpTest::SetUp();
    std::filesystem::create_directories(TempPath("pki"));
    absl::StatusOr<calib::testing::TestPki> pki = calib::testing::MakeTestPki(TempPath("pki"));
    ASSERT_TRUE(pki.ok()) << pki.status();
    pki_ = *pki;
  }
  calib::testing::TestPki pki_;
};

TEST_F(WebHttpsTest, ServesHttpsWithTheGrpcCertificateOnly) {
  ServerConfig config = WebConfig();
  config.tls_cert_file = pki_.server_cert;
  config.tls_key_file = pki_.server_key;
  absl::StatusOr<std::unique_ptr<CalibServer>> server = CalibServer::Start(config);
  ASSERT_TRUE(server.ok()) << server.status();
  const int port = (*server)->http_port();
  EXPECT_EQ((*server)->http_url(), absl::StrCat("https://127.0.0.1:", port));

  httplib::SSLClient trusting("127.0.0.1", port);
  trusting.set_ca_cert_path(pki_.ca_cert);
  trusting.enable_server_certificate_verification(true);
  httplib::Result ok = trusting.Get("/sessions");
  ASSERT_TRUE(ok) << httplib::to_string(ok.error());
  EXPECT_EQ(ok->status, 200);
  EXPECT_THAT(ok->body, HasSubstr(kHostileEscaped));

  httplib::SSLClient other("127.0.0.1", port);
  other.set_ca_cert_path(pki_.other_ca_cert);
  other.enable_server_certificate_verification(true);
  EXPECT_FALSE(other.Get("/sessions"));

  httplib::Client plain("127.0.0.1", port);
  plain.set_read_timeout(5, 0);
  httplib::Result cleartext = plain.Get("/sessions");
  EXPECT_FALSE(cleartext && cleartext->status == 200);
}

TEST_F(WebHttpsTest, MutualTlsRequiresAClientCertificate) {
  ServerConfig config = WebConfig();
  config.tls_cert_file = pki_.server_cert;
  config.tls_key_file = pki_.server_key;
  config.tls_client_ca_file = pki_.ca_cert;
  absl::StatusOr<std::unique_ptr<CalibServer>> server = CalibServer::Start(config);
  ASSERT_TRUE(server.ok()) << server.status();
  const int port = (*server)->http_port();

  httplib::SSLClient anonymous("127.0.0.1", port);
  anonymous.set_ca_cert_path(pki_.ca_cert);
  anonymous.enable_server_certificate_verification(true);
  httplib::Result refused = anonymous.Get("/sessions");
  EXPECT_FALSE(refused && refused->status == 200);

  httplib::SSLClient with_cert("127.0.0.1", port, pki_.client_cert, pki_.client_key);
  with_cert.set_ca_cert_path(pki_.ca_cert);
  with_cert.enable_server_certificate_verification(true);
  httplib::Result ok = with_cert.Get("/sessions");
  ASSERT_TRUE(ok) << httplib::to_string(ok.error());
  EXPECT_EQ(ok->status, 200);
}

TEST_F(WebHttpTest, APortInUseIsAnErrorNamingTheFlag) {
  std::unique_ptr<CalibServer> first;
  std::shared_ptr<grpc::Channel> channel;
  ASSERT_TRUE(testutil::StartLocalServer(WebConfig(), {}, &first, &channel).ok());
  ServerConfig config = WebConfig();
  config.http_port = first->http_port();
  EXPECT_THAT(UnavailableStartMessage(config), HasSubstr("--http-port"));
}

}  // namespace
}  // namespace calib::server
