// Authorizer: authentication, role checks, open methods, reloads, session ownership.
#include "server/auth/authorizer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "absl/strings/str_cat.h"

namespace calib::server::auth {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// SHA-256 hex of `s` by sha256sum(1): an implementation independent of the one under test.
std::string ShellSha256(const std::string& s) {
  const std::filesystem::path in =
      std::filesystem::temp_directory_path() / absl::StrCat("calib-auth-", ::getpid(), ".txt");
  { std::ofstream(in, std::ios::binary) << s; }
  FILE* pipe = ::popen(absl::StrCat("sha256sum ", in.string()).c_str(), "r");
  char buf[65] = {};
  const std::size_t n = pipe != nullptr ? std::fread(buf, 1, 64, pipe) : 0;
  if (pipe != nullptr) ::pclose(pipe);
  std::filesystem::remove(in);
  return std::string(buf, n);
}

std::string TokenYaml(const std::vector<std::tuple<std::string, std::string, std::string>>& t) {
  std::string yaml = "tokens:\n";
  for (const auto& [name, role, token] : t) {
    absl::StrAppend(&yaml, "  - name: ", name, "\n    role: ", role,
                    "\n    sha256: ", ShellSha256(token), "\n");
  }
  return yaml;
}

class AuthorizerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    absl::StatusOr<TokenSet> tokens = ParseTokenYaml(TokenYaml({{"cell-07", "cell", "cell-token"},
                                                                {"eng-1", "engineer", "eng-token"},
                                                                {"boss", "admin", "admin-token"}}),
                                                     "test");
    ASSERT_TRUE(tokens.ok()) << tokens.status();
    auth_ = std::make_unique<Authorizer>(*std::move(tokens), DefaultOpenMethods());
  }

  absl::StatusCode Code(absl::string_view method, std::optional<absl::string_view> header) {
    return auth_->Authorize(method, header).status().code();
  }

  std::unique_ptr<Authorizer> auth_;
};

constexpr char kCreateRobot[] = "/calib.v1.RobotService/CreateRobotModel";
constexpr char kSubmit[] = "/calib.v1.CalibrationService/SubmitCalibration";
constexpr char kCreateSession[] = "/calib.v1.SessionService/CreateSession";
constexpr char kHealth[] = "/grpc.health.v1.Health/Check";

TEST_F(AuthorizerTest, KnownTokensNameTheCallerAndItsRole) {
  absl::StatusOr<Caller> caller = auth_->Authorize(kCreateSession, "Bearer cell-token");
  ASSERT_TRUE(caller.ok()) << caller.status();
  EXPECT_EQ(caller->name, "cell-07");
  EXPECT_EQ(caller->role, Role::kCell);
  EXPECT_TRUE(caller->authenticated);
  // The scheme is case-insensitive (RFC 7235).
  EXPECT_EQ(auth_->Authorize(kCreateSession, "bearer eng-token")->name, "eng-1");
}

TEST_F(AuthorizerTest, MissingMalformedOrUnknownTokensAreUnauthenticated) {
  EXPECT_EQ(Code(kCreateSession, std::nullopt), absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(Code(kCreateSession, ""), absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(Code(kCreateSession, "cell-token"), absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(Code(kCreateSession, "Basic cell-token"), absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(Code(kCreateSession, "Bearer "), absl::StatusCode::kUnauthenticated);
  const absl::Status unknown = auth_->Authorize(kCreateSession, "Bearer s3cret-guess").status();
  EXPECT_EQ(unknown.code(), absl::StatusCode::kUnauthenticated);
  EXPECT_THAT(unknown.message(), Not(HasSubstr("s3cret-guess")));
  EXPECT_THAT(auth_->Authorize(kCreateSession, std::nullopt).status().message(),
              HasSubstr("authorization: Bearer TOKEN"));
}

TEST_F(AuthorizerTest, ARoleBelowTheMethodsIsPermissionDeniedNamingRoleAndMethod) {
  const absl::Status denied = auth_->Authorize(kCreateRobot, "Bearer eng-token").status();
  EXPECT_EQ(denied.code(), absl::StatusCode::kPermissionDenied);
  EXPECT_THAT(denied.message(), HasSubstr("role engineer"));
  EXPECT_THAT(denied.message(), HasSubstr("calib.v1.RobotService/CreateRobotModel"));
  EXPECT_THAT(denied.message(), HasSubstr("needs role admin"));
  EXPECT_THAT(denied.message(), Not(HasSubstr("eng-token")));
  EXPECT_EQ(Code(kSubmit, "Bearer cell-token"), absl::StatusCode::kPermissionDenied);
  // Exactly the minimum role is enough.
  EXPECT_EQ(Code(kSubmit, "Bearer eng-token"), absl::StatusCode::kOk);
  EXPECT_EQ(Code(kCreateRobot, "Bearer admin-token"), absl::StatusCode::kOk);
  EXPECT_EQ(Code(kCreateSession, "Bearer cell-token"), absl::StatusCode::kOk);
  // Unknown methods need admin.
  EXPECT_EQ(Code("/calib.v1.X/Y", "Bearer eng-token"), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(Code("/calib.v1.X/Y", "Bearer admin-token"), absl::StatusCode::kOk);
}

TEST_F(AuthorizerTest, OpenMethodsNeedNoToken) {
  EXPECT_EQ(Code(kHealth, std::nullopt), absl::StatusCode::kOk);
  EXPECT_EQ(Code(kHealth, "Bearer wrong"), absl::StatusCode::kOk);
  Authorizer closed(TokenSet(), {});
  EXPECT_EQ(closed.Authorize(kHealth, std::nullopt).status().code(),
            absl::StatusCode::kUnauthenticated);
}

TEST(AuthorizerDisabledTest, AllowsEverythingAnonymously) {
  Authorizer off;
  EXPECT_FALSE(off.enabled());
  absl::StatusOr<Caller> caller = off.Authorize(kCreateRobot, std::nullopt);
  ASSERT_TRUE(caller.ok());
  EXPECT_TRUE(caller->name.empty());
  EXPECT_TRUE(caller->MaySeeSession("cell-07"));
  EXPECT_TRUE(caller->MaySeeSession(""));
}

TEST_F(AuthorizerTest, ReloadAddsAndRemovesTokensAndABadFileKeepsTheOldOnes) {
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / absl::StrCat("calib-tokens-", ::getpid(), ".yaml");
  { std::ofstream(file) << TokenYaml({{"cell-08", "cell", "new-token"}}); }
  absl::StatusOr<std::size_t> n = auth_->ReloadTokens(file.string());
  ASSERT_TRUE(n.ok()) << n.status();
  EXPECT_EQ(*n, 1u);
  EXPECT_EQ(auth_->token_count(), 1u);
  EXPECT_EQ(Code(kCreateSession, "Bearer new-token"), absl::StatusCode::kOk);
  EXPECT_EQ(Code(kCreateSession, "Bearer cell-token"), absl::StatusCode::kUnauthenticated);

  { std::ofstream(file) << "tokens: [\n"; }
  EXPECT_EQ(auth_->ReloadTokens(file.string()).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Code(kCreateSession, "Bearer new-token"), absl::StatusCode::kOk);
  std::filesystem::remove(file);
  EXPECT_EQ(auth_->ReloadTokens(file.string()).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(Code(kCreateSession, "Bearer new-token"), absl::StatusCode::kOk);
}

TEST(SessionAccessTest, CellsSeeOnlyTheirOwnSessions) {
  const Caller cell{"cell-07", Role::kCell, true};
  const Caller engineer{"eng-1", Role::kEngineer, true};
  EXPECT_TRUE(cell.MaySeeSession("cell-07"));
  EXPECT_FALSE(cell.MaySeeSession("cell-08"));
  EXPECT_FALSE(cell.MaySeeSession(""));  // made without authentication
  EXPECT_TRUE(engineer.MaySeeSession("cell-08"));
  EXPECT_TRUE(engineer.MaySeeSession(""));
  // A cell caller without a name (no token of the file has one, but the rule must not
  // rest on that) owns nothing: not even the sessions made without authentication.
  const Caller nameless{"", Role::kCell, false};
  EXPECT_FALSE(nameless.MaySeeSession(""));
  const absl::Status denied =
      CheckSessionAccess(cell, "cell-08", "s-000001", "/calib.v1.CaptureService/UploadCapture");
  EXPECT_EQ(denied.code(), absl::StatusCode::kPermissionDenied);
  EXPECT_THAT(denied.message(), HasSubstr("'cell-07' has role cell"));
  EXPECT_THAT(denied.message(), HasSubstr("calib.v1.CaptureService/UploadCapture"));
  EXPECT_THAT(denied.message(), HasSubstr("'s-000001'"));
  EXPECT_THAT(denied.message(), Not(HasSubstr("cell-08")));
  EXPECT_TRUE(CheckSessionAccess(engineer, "cell-08", "s-000001", "/m").ok());
}

}  // namespace
}  // namespace calib::server::auth
