// calibd's security end to end (issue 8): calibd as a separate process with TLS (a
// throwaway CA made by openssl at test time), mutual TLS, token authentication with roles,
// SIGHUP reloads and the audit log, driven through calib::client and through calibctl.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "calib/client/client.h"
#include "calib/kinematics/model_file.h"
#include "calib/kinematics/presets.h"
#include "process_test.h"
#include "test_pki.h"

namespace calib {
namespace {

// How long a connect that must fail waits before it reports (its outcome does not depend on
// the machine's speed, only how long the refusal takes to show).
constexpr absl::Duration kRefusedConnect = absl::Seconds(3);

using client::Client;
using client::ConnectionOptions;
using ::testing::HasSubstr;
using ::testing::Not;

// The tokens of the token file, by name: name -> {role, token}.
struct TokenSpec {
  std::string name;
  std::string role;
  std::string token;
};
const TokenSpec kCell{"cell-07", "cell", "cell-07-0123456789abcdef"};
const TokenSpec kOtherCell{"cell-08", "cell", "cell-08-0123456789abcdef"};
const TokenSpec kEngineer{"eng-1", "engineer", "eng-1-0123456789abcdef"};
const TokenSpec kAdmin{"boss", "admin", "boss-0123456789abcdef"};
const std::vector<double> kJoints = {0, -30, 60, 0, 45, 0};

// Writes the token file of `tokens` (hashes by sha256sum).
void WriteTokenFile(const std::string& path, const std::vector<TokenSpec>& tokens) {
  std::string yaml = "tokens:\n";
  for (const TokenSpec& t : tokens) {
    absl::StatusOr<std::string> hash = testing::ShellSha256(t.token);
    ASSERT_TRUE(hash.ok()) << hash.status();
    absl::StrAppend(&yaml, "  - name: ", t.name, "\n    role: ", t.role, "\n    sha256: ", *hash,
                    "\n");
  }
  std::ofstream(path) << yaml;
}

std::vector<float> RandomScan(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-50.f, 50.f);
  std::vector<float> xyz(3 * 2000);
  for (float& v : xyz) v = u(rng);
  return xyz;
}

class SecurityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(std::filesystem::create_directory(root_.path() + "/pki"));
    absl::StatusOr<testing::TestPki> pki = testing::MakeTestPki(root_.path() + "/pki");
    ASSERT_TRUE(pki.ok()) << pki.status();
    pki_ = *pki;
    tokens_file_ = root_.path() + "/tokens.yaml";
    WriteTokenFile(tokens_file_, {kCell, kOtherCell, kEngineer, kAdmin});
  }
  void TearDown() override {
    if (HasFailure() && server_.running()) {
      std::cerr << "---- calibd log ----\n" << server_.ReadLog() << "\n";
    }
  }

  void Start(std::vector<std::string> args) {
    args.insert(args.begin(), {"--workers", "1"});
    absl::Status s = server_.Start(kCalibd, root_.path() + "/data", args);
    ASSERT_TRUE(s.ok()) << s;
  }
  std::vector<std::string> TlsArgs() const {
    return {"--tls-cert", pki_.server_cert, "--tls-key", pki_.server_key};
  }

  // Options of a TLS client that trusts the test CA and presents `token`. The connect
  // timeout is generous: calibd under ASan or TSan on a loaded 2-core machine can take
  // seconds for a TLS handshake. Connects that must fail use kRefusedConnect instead.
  ConnectionOptions Options(const std::string& token, bool tls = true,
                            absl::Duration connect_timeout = absl::Seconds(30)) const {
    ConnectionOptions o;
    o.connect_timeout = connect_timeout;
    if (tls) o.tls_ca_file = pki_.ca_cert;
    o.token = token;
    return o;
  }
  Client ConnectOrDie(const ConnectionOptions& o) {
    absl::StatusOr<Client> c = Client::Connect(server_.address(), o);
    EXPECT_TRUE(c.ok()) << c.status();
    if (c.ok()) return *c;
    // Not connected: a client whose calls fail (the test goes on and reports them), never
    // one over a null connection.
    return Client(*client::MakeConnection(server_.address(), o));
  }

  // calibctl against the server; `token` through CALIB_TOKEN unless empty.
  // `timeout_s` also bounds the wait for the connection (calibctl --timeout).
  RunResult Calibctl(std::vector<std::string> args, const std::string& token = "", bool tls = true,
                     int timeout_s = 10) {
    std::vector<std::string> global = {"--server", server_.address(), "--quiet", "--timeout",
                                       absl::StrCat(timeout_s)};
    if (tls) global.insert(global.end(), {"--tls-ca", pki_.ca_cert});
    args.insert(args.begin(), global.begin(), global.end());
    std::map<std::string, std::string> env;
    if (!token.empty()) env["CALIB_TOKEN"] = token;
    return RunProcess(kCalibctl, args, env, 60);
  }

  TempDir root_;
  testing::TestPki pki_;
  std::string tokens_file_;
  CalibdProcess server_;
};

TEST_F(SecurityTest, TlsServesTheLibraryAndCalibctl) {
  Start(TlsArgs());
  Client c = ConnectOrDie(Options(""));
  absl::StatusOr<client::HealthState> health = c.CheckHealth();
  ASSERT_TRUE(health.ok()) << health.status();
  EXPECT_EQ(*health, client::HealthState::kServing);
  EXPECT_TRUE(c.ListRobotModels().ok());
  // By name: the certificate is for localhost too.
  ConnectionOptions by_name = Options("");
  by_name.tls_server_name = "localhost";
  EXPECT_TRUE(ConnectOrDie(by_name).CheckHealth().ok());

  const RunResult r = Calibctl({"health"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("SERVING"));
  EXPECT_EQ(Calibctl({"robots"}).exit_code, 0);
  // The probe command of the manifests: health after the subcommand's flags.
  EXPECT_EQ(
      RunProcess(kCalibctl, {"health", "--server", server_.address(), "--tls-ca", pki_.ca_cert})
          .exit_code,
      0);
}

TEST_F(SecurityTest, AClientWithoutTheCaFailsWithUnavailableAndSaysWhatToCheck) {
  Start(TlsArgs());
  absl::StatusOr<Client> plain =
      Client::Connect(server_.address(), Options("", /*tls=*/false, kRefusedConnect));
  ASSERT_FALSE(plain.ok());
  EXPECT_EQ(plain.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(plain.status().message(), HasSubstr("plaintext: if calibd serves TLS"));
  EXPECT_THAT(plain.status().message(), HasSubstr("--tls-ca"));

  ConnectionOptions wrong_ca = Options("", /*tls=*/true, kRefusedConnect);
  wrong_ca.tls_ca_file = pki_.other_ca_cert;
  absl::StatusOr<Client> untrusted = Client::Connect(server_.address(), wrong_ca);
  ASSERT_FALSE(untrusted.ok());
  EXPECT_EQ(untrusted.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(untrusted.status().message(), HasSubstr("This client uses TLS"));

  const RunResult r = Calibctl({"health"}, "", /*tls=*/false, /*timeout_s=*/3);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("UNAVAILABLE"));
  EXPECT_THAT(r.err, HasSubstr("--tls-ca"));
  const RunResult other = RunProcess(kCalibctl, {"--server", server_.address(), "--timeout", "3",
                                                 "--tls-ca", pki_.other_ca_cert, "health"});
  EXPECT_EQ(other.exit_code, 1);
  EXPECT_THAT(other.err, HasSubstr("UNAVAILABLE"));
}

TEST_F(SecurityTest, MutualTlsRefusesAClientWithoutACertificate) {
  std::vector<std::string> args = TlsArgs();
  args.insert(args.end(), {"--tls-client-ca", pki_.ca_cert});
  Start(args);
  absl::StatusOr<Client> anonymous =
      Client::Connect(server_.address(), Options("", /*tls=*/true, kRefusedConnect));
  ASSERT_FALSE(anonymous.ok());
  EXPECT_EQ(anonymous.status().code(), absl::StatusCode::kUnavailable);

  ConnectionOptions with_cert = Options("");
  with_cert.tls_client_cert_file = pki_.client_cert;
  with_cert.tls_client_key_file = pki_.client_key;
  EXPECT_TRUE(ConnectOrDie(with_cert).ListRobotModels().ok());

  EXPECT_EQ(Calibctl({"health"}, "", true, /*timeout_s=*/3).exit_code, 1);
  const RunResult r =
      Calibctl({"--tls-cert", pki_.client_cert, "--tls-key", pki_.client_key, "health"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

// --- Roles ------------------------------------------------------------------------

constexpr absl::StatusCode OK = absl::StatusCode::kOk;
constexpr absl::StatusCode PD = absl::StatusCode::kPermissionDenied;
constexpr absl::StatusCode UN = absl::StatusCode::kUnauthenticated;

enum class Call {
  kListRobots,
  kRegisterRobot,
  kCreateSession,
  kUploadOwn,
  kUploadOthers,
  kReadOwn,
  kReadOthers,
  kSubmit,
  kCancel,
  kReportOthers,
  kDeleteSession,
  kHealth,
};

// The expected outcome of each kind of call for each caller (docs/server.md's table; there
// is no DeleteRobotModel RPC: DeleteSession is the admin-only delete).
struct Row {
  Call call;
  const char* name;
  absl::StatusCode cell, engineer, admin, no_token, unknown_token;
};
const Row kRoleTable[] = {
    {Call::kListRobots, "list robots", OK, OK, OK, UN, UN},
    {Call::kRegisterRobot, "register robot", PD, PD, OK, UN, UN},
    {Call::kCreateSession, "create session", OK, OK, OK, UN, UN},
    {Call::kUploadOwn, "upload to own session", OK, OK, OK, UN, UN},
    {Call::kUploadOthers, "upload to another's session", PD, OK, OK, UN, UN},
    {Call::kReadOwn, "read own session", OK, OK, OK, UN, UN},
    {Call::kReadOthers, "read another's session", PD, OK, OK, UN, UN},
    {Call::kSubmit, "submit calibration", PD, OK, OK, UN, UN},
    {Call::kCancel, "cancel job", PD, OK, OK, UN, UN},
    {Call::kReportOthers, "report of another's job", PD, OK, OK, UN, UN},
    {Call::kDeleteSession, "delete session", PD, PD, OK, UN, UN},
    {Call::kHealth, "health", OK, OK, OK, OK, OK},
};

struct Caller {
  const char* label;
  std::string token;
  absl::StatusCode Row::*expected;
  int index;
};
const Caller kCallers[] = {
    {"cell", kCell.token, &Row::cell, 0},
    {"engineer", kEngineer.token, &Row::engineer, 1},
    {"admin", kAdmin.token, &Row::admin, 2},
    {"no token", "", &Row::no_token, 3},
    {"unknown token", "not-a-known-token", &Row::unknown_token, 4},
};

// What the role calls work on: made by cell-08 (another cell) and the admin.
struct Fixture {
  std::string others_session;        // cell-08's, with 6 measured captures
  std::string job;                   // a job of it
  std::vector<std::string> victims;  // cell-08's sessions, one per caller, to delete
};

class RoleTest : public SecurityTest {
 protected:
  void SetUp() override {
    SecurityTest::SetUp();
    if (HasFatalFailure()) return;
    std::vector<std::string> args = TlsArgs();
    args.insert(args.end(), {"--auth-tokens", tokens_file_});
    Start(args);
    if (HasFatalFailure()) return;
    Client other = ConnectOrDie(Options(kOtherCell.token));
    absl::StatusOr<v1::Session> s = other.CreateSession("rb5-850", "cell-08's");
    ASSERT_TRUE(s.ok()) << s.status();
    fx_.others_session = s->session_id();
    for (int pose = 0; pose < 6; ++pose) {
      ASSERT_TRUE(
          other.AddMeasuredCapture(fx_.others_session, pose, kJoints, 400 + pose, 10 * pose, 300)
              .ok());
    }
    for (std::size_t i = 0; i < std::size(kCallers); ++i) {
      absl::StatusOr<v1::Session> v = other.CreateSession("rb5-850", "victim");
      ASSERT_TRUE(v.ok()) << v.status();
      fx_.victims.push_back(v->session_id());
    }
    absl::StatusOr<v1::Job> job =
        ConnectOrDie(Options(kAdmin.token)).SubmitCalibration(fx_.others_session);
    ASSERT_TRUE(job.ok()) << job.status();
    fx_.job = job->job_id();
    // Done before the table runs, so that its report can be fetched (a running job's is
    // FAILED_PRECONDITION for every role).
    ASSERT_TRUE(ConnectOrDie(Options(kAdmin.token)).Wait(fx_.job).ok());
  }

  // One call of `call` as `caller` through the library; `own` is the session the caller
  // created in the table (empty before, or when it could not).
  absl::Status Do(Client& c, Call call, const Caller& caller, std::string& own) {
    const int pose = 100 + caller.index;
    switch (call) {
      case Call::kListRobots:
        return c.ListRobotModels().status();
      case Call::kRegisterRobot: {
        kinematics::RobotModel model = kinematics::Ur5e();
        model.name = absl::StrCat("ur5e-", caller.index);
        return c.CreateRobotModel(kinematics::ModelToYaml(model)).status();
      }
      case Call::kCreateSession: {
        absl::StatusOr<v1::Session> s = c.CreateSession("rb5-850", caller.label);
        if (s.ok()) own = s->session_id();
        return s.status();
      }
      case Call::kUploadOwn:
        return c
            .UploadCapture(own.empty() ? fx_.others_session : own, pose, kJoints, RandomScan(pose))
            .status();
      case Call::kUploadOthers:
        return c.UploadCapture(fx_.others_session, pose, kJoints, RandomScan(pose)).status();
      case Call::kReadOwn:
        return c.GetSession(own.empty() ? fx_.others_session : own).status();
      case Call::kReadOthers:
        return c.GetSession(fx_.others_session).status();
      case Call::kSubmit:
        return c.SubmitCalibration(fx_.others_session).status();
      case Call::kCancel:
        return c.CancelJob(fx_.job).status();
      case Call::kReportOthers:
        return c.GetReport(fx_.job).status();
      case Call::kDeleteSession:
        return c.DeleteSession(fx_.victims[caller.index]);
      case Call::kHealth:
        return c.CheckHealth().status();
    }
    return absl::InternalError("unknown call");
  }

  Fixture fx_;
};

TEST_F(RoleTest, EveryRoleAgainstEveryKindOfCallThroughTheLibrary) {
  for (const Caller& caller : kCallers) {
    ConnectionOptions o = Options(caller.token);
    absl::StatusOr<Client> c = Client::Connect(server_.address(), o);
    ASSERT_TRUE(c.ok()) << c.status();
    std::string own;
    for (const Row& row : kRoleTable) {
      const absl::Status s = Do(*c, row.call, caller, own);
      EXPECT_EQ(s.code(), row.*caller.expected) << caller.label << " / " << row.name << ": " << s;
      // Refusals never echo the token.
      if (!caller.token.empty()) {
        EXPECT_THAT(s.message(), Not(HasSubstr(caller.token)));
      }
    }
  }
  // The refused upload stored nothing; the engineer's and admin's did.
  absl::StatusOr<std::vector<v1::Capture>> captures =
      ConnectOrDie(Options(kAdmin.token)).ListCaptures(fx_.others_session);
  ASSERT_TRUE(captures.ok()) << captures.status();
  std::vector<int> poses;
  for (const v1::Capture& capture : *captures) poses.push_back(capture.pose_id());
  EXPECT_EQ(poses, (std::vector<int>{0, 1, 2, 3, 4, 5, 101, 102}));
}

TEST_F(RoleTest, RefusalsNameTheRoleAndTheMethodAndCellsListOnlyTheirOwnSessions) {
  Client cell = ConnectOrDie(Options(kCell.token));
  const absl::Status denied = cell.SubmitCalibration(fx_.others_session).status();
  EXPECT_EQ(denied.code(), PD);
  EXPECT_THAT(denied.message(), HasSubstr("'cell-07' has role cell"));
  EXPECT_THAT(denied.message(), HasSubstr("calib.v1.CalibrationService/SubmitCalibration"));
  EXPECT_THAT(denied.message(), HasSubstr("needs role engineer"));
  const absl::Status not_own = cell.GetSession(fx_.others_session).status();
  EXPECT_THAT(not_own.message(), HasSubstr("only on the sessions it created"));
  EXPECT_EQ(cell.GetJob(fx_.job).status().code(), PD);
  EXPECT_EQ(cell.ListCaptures(fx_.others_session).status().code(), PD);
  const absl::Status anonymous = ConnectOrDie(Options("")).ListRobotModels().status();
  EXPECT_THAT(anonymous.message(), HasSubstr("needs a token"));

  absl::StatusOr<v1::Session> mine = cell.CreateSession("rb5-850", "mine");
  ASSERT_TRUE(mine.ok()) << mine.status();
  absl::StatusOr<std::vector<v1::Session>> listed = cell.ListSessions();
  ASSERT_TRUE(listed.ok()) << listed.status();
  ASSERT_EQ(listed->size(), 1u);
  EXPECT_EQ(listed->front().session_id(), mine->session_id());
  absl::StatusOr<std::vector<v1::Job>> jobs = cell.ListJobs();
  ASSERT_TRUE(jobs.ok()) << jobs.status();
  EXPECT_TRUE(jobs->empty());
  absl::StatusOr<std::vector<v1::Session>> all =
      ConnectOrDie(Options(kEngineer.token)).ListSessions();
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->size(), 1 + 1 + std::size(kCallers));
  EXPECT_EQ(ConnectOrDie(Options(kEngineer.token)).ListJobs()->size(), 1u);
}

// The same table through calibctl: exit 0 for OK, 1 with the code name on stderr.
TEST_F(RoleTest, EveryRoleAgainstEveryKindOfCallThroughCalibctl) {
  const std::string scan = root_.path() + "/scan.xyz";
  {
    std::ofstream out(scan);
    const std::vector<float> xyz = RandomScan(3);
    for (std::size_t i = 0; i < xyz.size(); i += 3) {
      out << xyz[i] << " " << xyz[i + 1] << " " << xyz[i + 2] << "\n";
    }
  }
  const std::string model = root_.path() + "/model.yaml";
  std::ofstream(model) << kinematics::ModelToYaml(kinematics::Ur5e());
  for (const Caller& caller : kCallers) {
    std::string own;
    for (const Row& row : kRoleTable) {
      const std::string pose = absl::StrCat(200 + caller.index);
      const std::string target = own.empty() ? fx_.others_session : own;
      std::vector<std::string> args;
      switch (row.call) {
        case Call::kListRobots:
          args = {"robots"};
          break;
        case Call::kRegisterRobot:
          args = {"robots", "register", model, "--name", absl::StrCat("cli-", caller.index)};
          break;
        case Call::kCreateSession:
          args = {"sessions", "create", "--robot", "rb5-850"};
          break;
        case Call::kUploadOwn:
          args = {"captures", "upload",          "-s", target, "--pose", pose,
                  "--joints", "0,-30,60,0,45,0", scan};
          break;
        case Call::kUploadOthers:
          args = {"captures", "upload",          "-s", fx_.others_session, "--pose", pose,
                  "--joints", "0,-30,60,0,45,0", scan};
          break;
        case Call::kReadOwn:
          args = {"sessions", "get", target};
          break;
        case Call::kReadOthers:
          args = {"sessions", "get", fx_.others_session};
          break;
        case Call::kSubmit:
          args = {"calibrate", "-s", fx_.others_session};
          break;
        case Call::kCancel:
          args = {"jobs", "cancel", fx_.job};
          break;
        case Call::kReportOthers:
          args = {"report", fx_.job, "-o",
                  absl::StrCat(root_.path(), "/report-", caller.index, ".html")};
          break;
        case Call::kDeleteSession:
          args = {"sessions", "delete", fx_.victims[caller.index]};
          break;
        case Call::kHealth:
          args = {"health"};
          break;
      }
      // The cell passes its token as a flag, the others through CALIB_TOKEN.
      if (caller.index == 0) args.insert(args.begin(), {"--token", caller.token});
      const RunResult r = Calibctl(args, caller.index == 0 ? "" : caller.token);
      const absl::StatusCode want = row.*caller.expected;
      // A random cloud has no jig: the upload succeeds, calibctl exits 1 for the rejection.
      const bool rejected_scan =
          r.exit_code == 1 && absl::StrContains(r.err, "stored but rejected");
      if (want == OK) {
        EXPECT_TRUE(r.exit_code == 0 || rejected_scan)
            << caller.label << " / " << row.name << ": " << r.err;
      } else {
        EXPECT_EQ(r.exit_code, 1) << caller.label << " / " << row.name;
        EXPECT_THAT(r.err, HasSubstr(absl::StatusCodeToString(want)))
            << caller.label << " / " << row.name;
      }
      if (row.call == Call::kCreateSession && r.exit_code == 0) {
        own = r.out.substr(0, r.out.find('\n'));
      }
    }
  }
}

// --- Reload and audit -------------------------------------------------------------

TEST_F(SecurityTest, SighupReloadAddsAndRemovesTokensAndABadFileKeepsTheOldOnes) {
  WriteTokenFile(tokens_file_, {kCell});
  Start({"--auth-tokens", tokens_file_});
  const TokenSpec added{"cell-09", "cell", "cell-09-fedcba9876543210"};
  Client old_token = ConnectOrDie(Options(kCell.token, /*tls=*/false));
  Client new_token = ConnectOrDie(Options(added.token, /*tls=*/false));
  EXPECT_TRUE(old_token.ListRobotModels().ok());
  EXPECT_EQ(new_token.ListRobotModels().status().code(), UN);

  WriteTokenFile(tokens_file_, {added});
  server_.Signal(SIGHUP);
  ASSERT_TRUE(server_.WaitForLog("SIGHUP: reloaded 1 token(s)"));
  EXPECT_TRUE(new_token.ListRobotModels().ok());
  EXPECT_EQ(old_token.ListRobotModels().status().code(), UN);

  std::ofstream(tokens_file_) << "tokens:\n  - name: x\n    role: superuser\n";
  server_.Signal(SIGHUP);
  ASSERT_TRUE(server_.WaitForLog("SIGHUP: tokens not reloaded, the old ones stay"));
  EXPECT_THAT(server_.ReadLog(), HasSubstr("role 'superuser'"));
  EXPECT_TRUE(new_token.ListRobotModels().ok());
  EXPECT_EQ(old_token.ListRobotModels().status().code(), UN);
  // Still serving: SIGHUP does not stop calibd.
  EXPECT_TRUE(new_token.CheckHealth().ok());
}

// Health is open by default; with nothing open it needs a token like everything else. (gRPC's
// health service does not ask the gate: the interceptor's backstop refuses the call.)
TEST_F(SecurityTest, WithNoOpenMethodsHealthNeedsAToken) {
  Start({"--auth-tokens", tokens_file_, "--auth-open-methods", ""});
  // The known client first: its Connect waits until calibd answers, so the anonymous call
  // below meets a running server (UNAUTHENTICATED), not a starting one (UNAVAILABLE).
  Client engineer = ConnectOrDie(Options(kEngineer.token, /*tls=*/false));
  absl::StatusOr<Client> anonymous =
      Client(*client::MakeConnection(server_.address(), Options("", /*tls=*/false)));
  EXPECT_EQ(anonymous->CheckHealth().status().code(), UN);
  absl::StatusOr<client::HealthState> known = engineer.CheckHealth();
  ASSERT_TRUE(known.ok()) << known.status();
  EXPECT_EQ(*known, client::HealthState::kServing);
  const RunResult r = Calibctl({"health"}, "", /*tls=*/false);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("UNAUTHENTICATED"));
}

TEST_F(SecurityTest, OneAuditLinePerMutatingCallWithTheTokensName) {
  Start({"--auth-tokens", tokens_file_});
  Client cell = ConnectOrDie(Options(kCell.token, /*tls=*/false));
  ASSERT_TRUE(cell.CreateSession("rb5-850", "audited").ok());
  EXPECT_TRUE(server_.WaitForLog(
      "audit method=calib.v1.SessionService/CreateSession token=\"cell-07\" role=cell "
      "status=OK peer=\"ipv4:127.0.0.1:"));
  EXPECT_EQ(cell.CreateRobotModel(kinematics::ModelToYaml(kinematics::Ur5e())).status().code(), PD);
  EXPECT_TRUE(server_.WaitForLog(
      "audit method=calib.v1.RobotService/CreateRobotModel token=\"cell-07\" role=cell "
      "status=PERMISSION_DENIED"));
  Client stranger = ConnectOrDie(Options("guess", /*tls=*/false));
  EXPECT_EQ(stranger.CreateSession("rb5-850").status().code(), UN);
  EXPECT_TRUE(
      server_.WaitForLog("audit method=calib.v1.SessionService/CreateSession token=- role=- "
                         "status=UNAUTHENTICATED"));
  // Reads are not audited; the token itself never appears in the log.
  ASSERT_TRUE(cell.ListRobotModels().ok());
  ASSERT_TRUE(cell.CreateSession("rb5-850", "second").ok());
  ASSERT_TRUE(server_.WaitForLog(
      "audit method=calib.v1.SessionService/CreateSession token=\"cell-07\"", 2));
  const std::string log = server_.ReadLog();
  EXPECT_THAT(log, Not(HasSubstr("audit method=calib.v1.RobotService/ListRobotModels")));
  EXPECT_THAT(log, Not(HasSubstr(kCell.token)));
  EXPECT_THAT(log, HasSubstr("token authentication on: 4 token(s)"));
}

}  // namespace
}  // namespace calib
