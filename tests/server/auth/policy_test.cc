// The per-method policy table against the calib.v1 protos, and open-method matching.
#include "server/auth/policy.h"

#include <gmock/gmock.h>
#include <google/protobuf/descriptor.h>
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "calib/v1/capture.pb.h"
#include "calib/v1/compensation.pb.h"
#include "calib/v1/job.pb.h"
#include "calib/v1/planning.pb.h"
#include "calib/v1/robot.pb.h"
#include "calib/v1/session.pb.h"

namespace calib::server::auth {
namespace {

// Every RPC of the calib.v1 services, from the generated descriptors.
std::set<std::string> ProtoMethods() {
  // Touch one message of each file so that its descriptor is in the generated pool.
  const google::protobuf::FileDescriptor* files[] = {
      v1::RobotModel::descriptor()->file(), v1::Session::descriptor()->file(),
      v1::Capture::descriptor()->file(), v1::Job::descriptor()->file(),
      v1::PlanPosesRequest::descriptor()->file(), v1::CompensateRequest::descriptor()->file()};
  std::set<std::string> methods;
  for (const google::protobuf::FileDescriptor* file : files) {
    for (int s = 0; s < file->service_count(); ++s) {
      const google::protobuf::ServiceDescriptor* service = file->service(s);
      for (int m = 0; m < service->method_count(); ++m) {
        methods.insert(absl::StrCat("/", service->full_name(), "/", service->method(m)->name()));
      }
    }
  }
  return methods;
}

TEST(PolicyTest, TheTableHasExactlyOneRowPerRpcOfTheProtos) {
  std::set<std::string> all;  // every row
  std::set<std::string> rows;
  for (const MethodRule& rule : MethodRules()) {
    const std::string method(rule.method);
    EXPECT_FALSE(all.contains(method)) << "twice: " << rule.method;
    all.insert(method);
    if (absl::StartsWith(method, "/calib.v1.")) rows.insert(method);
  }
  const std::set<std::string> protos = ProtoMethods();
  EXPECT_EQ(protos.size(), 23u);  // keep docs/server.md's table in step when this changes
  EXPECT_EQ(rows, protos);
  // Besides: health and both reflection versions, readable by any token when not open.
  for (const char* grpc_method : {"/grpc.health.v1.Health/Check", "/grpc.health.v1.Health/Watch",
                                  "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
                                  "/grpc.reflection.v1.ServerReflection/ServerReflectionInfo"}) {
    EXPECT_TRUE(all.contains(grpc_method)) << grpc_method;
    EXPECT_EQ(RuleFor(grpc_method).min_role, Role::kCell) << grpc_method;
    EXPECT_FALSE(RuleFor(grpc_method).mutating) << grpc_method;
  }
  EXPECT_EQ(all.size(), protos.size() + 4);
}

// The verbs of the API: reads are Get/List/Watch, Plan (PlanPoses computes a plan and
// stores nothing), Compensate and Verify (computations from a stored result or the request
// that store nothing), everything else changes state. Written independently of the table's
// `mutating` column.
bool ReadsOnly(absl::string_view method) {
  const absl::string_view name = method.substr(method.rfind('/') + 1);
  return absl::StartsWith(name, "Get") || absl::StartsWith(name, "List") ||
         absl::StartsWith(name, "Watch") || absl::StartsWith(name, "Plan") ||
         name == "Compensate" || name == "Verify";
}

TEST(PolicyTest, EveryStateChangingCallIsAuditedAndEveryReadIsOpenToCells) {
  for (const MethodRule& rule : MethodRules()) {
    if (!absl::StartsWith(rule.method, "/calib.v1.")) continue;  // gRPC's: checked above
    EXPECT_EQ(rule.mutating, !ReadsOnly(rule.method)) << rule.method;
    if (ReadsOnly(rule.method)) {
      EXPECT_EQ(rule.min_role, Role::kCell) << rule.method;
    }
  }
}

TEST(PolicyTest, RolesOfTheIssue) {
  // issue 8: engineers submit and cancel; admins register robots (and delete sessions).
  EXPECT_EQ(RuleFor("/calib.v1.CalibrationService/SubmitCalibration").min_role, Role::kEngineer);
  EXPECT_EQ(RuleFor("/calib.v1.CalibrationService/CancelJob").min_role, Role::kEngineer);
  EXPECT_EQ(RuleFor("/calib.v1.RobotService/CreateRobotModel").min_role, Role::kAdmin);
  EXPECT_EQ(RuleFor("/calib.v1.SessionService/DeleteSession").min_role, Role::kAdmin);
  EXPECT_EQ(RuleFor("/calib.v1.SessionService/CreateSession").min_role, Role::kCell);
  EXPECT_EQ(RuleFor("/calib.v1.CaptureService/UploadCapture").min_role, Role::kCell);
  EXPECT_FALSE(SeesAllSessions(Role::kCell));
  EXPECT_TRUE(SeesAllSessions(Role::kEngineer));
  EXPECT_TRUE(SeesAllSessions(Role::kAdmin));
}

TEST(PolicyTest, UnknownMethodsNeedAdmin) {
  const MethodRule rule = RuleFor("/calib.v2.Future/Thing");
  EXPECT_EQ(rule.min_role, Role::kAdmin);
  EXPECT_TRUE(rule.mutating);
}

TEST(PolicyTest, RoleNamesRoundTrip) {
  for (Role role : {Role::kCell, Role::kEngineer, Role::kAdmin}) {
    absl::StatusOr<Role> parsed = ParseRole(RoleName(role));
    ASSERT_TRUE(parsed.ok()) << parsed.status();
    EXPECT_EQ(*parsed, role);
  }
  EXPECT_EQ(ParseRole("Admin").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseRole("").status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(OpenMethodTest, ServiceAndMethodEntries) {
  const std::vector<std::string> open = DefaultOpenMethods();
  EXPECT_TRUE(IsOpenMethod("/grpc.health.v1.Health/Check", open));
  EXPECT_TRUE(IsOpenMethod("/grpc.health.v1.Health/Watch", open));
  EXPECT_TRUE(IsOpenMethod("/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", open));
  EXPECT_FALSE(IsOpenMethod("/calib.v1.RobotService/ListRobotModels", open));
  // A service name is not a prefix match.
  EXPECT_FALSE(IsOpenMethod("/grpc.health.v1.HealthX/Check", open));
  EXPECT_FALSE(IsOpenMethod("/grpc.health.v1/Check", open));

  const std::vector<std::string> one = {"/calib.v1.RobotService/ListRobotModels"};
  EXPECT_TRUE(IsOpenMethod("/calib.v1.RobotService/ListRobotModels", one));
  EXPECT_FALSE(IsOpenMethod("/calib.v1.RobotService/ListRobotModelsX", one));
  EXPECT_FALSE(IsOpenMethod("/calib.v1.RobotService/CreateRobotModel", one));
  EXPECT_FALSE(IsOpenMethod("/grpc.health.v1.Health/Check", {}));
  EXPECT_FALSE(IsOpenMethod("/grpc.health.v1.Health/Check", {std::string()}));
}

}  // namespace
}  // namespace calib::server::auth
