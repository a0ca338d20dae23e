#include "server/auth/policy.h"

#include <iterator>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"

namespace calib::server::auth {
namespace {

constexpr absl::string_view kRoleNames[] = {"cell", "engineer", "admin"};

constexpr Role kCell = Role::kCell;
constexpr Role kEngineer = Role::kEngineer;
constexpr Role kAdmin = Role::kAdmin;
constexpr bool kMutating = true;
constexpr bool kReading = false;

// The policy. Session-scoped calls (a session_id or a job of a session) are further limited
// for kCell to the sessions it created (SeesAllSessions), by the services.
constexpr MethodRule kRules[] = {
    {"/calib.v1.RobotService/ListRobotModels", kCell, kReading},
    {"/calib.v1.RobotService/GetRobotModel", kCell, kReading},
    {"/calib.v1.RobotService/CreateRobotModel", kAdmin, kMutating},
    {"/calib.v1.SessionService/CreateSession", kCell, kMutating},
    {"/calib.v1.SessionService/GetSession", kCell, kReading},
    {"/calib.v1.SessionService/ListSessions", kCell, kReading},
    {"/calib.v1.SessionService/DeleteSession", kAdmin, kMutating},
    {"/calib.v1.CaptureService/UploadCapture", kCell, kMutating},
    {"/calib.v1.CaptureService/AddMeasuredCapture", kCell, kMutating},
    {"/calib.v1.CaptureService/GetCapture", kCell, kReading},
    {"/calib.v1.CaptureService/ListCaptures", kCell, kReading},
    {"/calib.v1.CaptureService/DeleteCapture", kCell, kMutating},
    {"/calib.v1.CaptureService/ReprocessCapture", kCell, kMutating},
    {"/calib.v1.CalibrationService/SubmitCalibration", kEngineer, kMutating},
    {"/calib.v1.CalibrationService/GetJob", kCell, kReading},
    {"/calib.v1.CalibrationService/ListJobs", kCell, kReading},
    {"/calib.v1.CalibrationService/CancelJob", kEngineer, kMutating},
    {"/calib.v1.CalibrationService/WatchJob", kCell, kReading},
    {"/calib.v1.CalibrationService/GetJobResult", kCell, kReading},
    {"/calib.v1.CalibrationService/GetJobReport", kCell, kReading},
    // Computes from a stored result (or a model) and a session's captures; stores nothing.
    {"/calib.v1.CalibrationService/Verify", kCell, kReading},
    // Computes a plan, stores nothing.
    {"/calib.v1.PlanningService/PlanPoses", kCell, kReading},
    // Computes from a stored result or the request; stores nothing.
    {"/calib.v1.CompensationService/Compensate", kCell, kReading},
    // gRPC's own services, for when they are not open (auth_open_methods): any token.
    {"/grpc.health.v1.Health/Check", kCell, kReading},
    {"/grpc.health.v1.Health/Watch", kCell, kReading},
    {"/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", kCell, kReading},
    {"/grpc.reflection.v1.ServerReflection/ServerReflectionInfo", kCell, kReading},
};

}  // namespace

absl::string_view RoleName(Role role) {
  const auto i = static_cast<std::size_t>(role) - 1;
  return i < std::size(kRoleNames) ? kRoleNames[i] : "unknown";
}

absl::StatusOr<Role> ParseRole(absl::string_view name) {
  for (std::size_t i = 0; i < std::size(kRoleNames); ++i) {
    if (name == kRoleNames[i]) return static_cast<Role>(i + 1);
  }
  return absl::InvalidArgumentError(
      absl::StrCat("role '", name.substr(0, 32), "' is not one of cell, engineer, admin"));
}

absl::Span<const MethodRule> MethodRules() { return kRules; }

MethodRule RuleFor(absl::string_view method) {
  for (const MethodRule& rule : kRules) {
    if (rule.method == method) return rule;
  }
  return MethodRule{method, kAdmin, kMutating};
}

std::vector<std::string> DefaultOpenMethods() {
  return {"grpc.health.v1.Health", "grpc.reflection.v1alpha.ServerReflection",
          "grpc.reflection.v1.ServerReflection"};
}

bool IsOpenMethod(absl::string_view method, absl::Span<const std::string> open_methods) {
  absl::ConsumePrefix(&method, "/");
  const absl::string_view service = method.substr(0, method.find('/'));
  for (absl::string_view entry : open_methods) {
    absl::ConsumePrefix(&entry, "/");
    if (!entry.empty() && (entry == service || entry == method)) return true;
  }
  return false;
}

}  // namespace calib::server::auth
