// Who may call what: the roles of --auth-tokens and the one per-method policy table of
// calibd (docs/server.md "Authentication and roles" shows the same table). gRPC-free.
#ifndef CALIB_SERVER_AUTH_POLICY_H_
#define CALIB_SERVER_AUTH_POLICY_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"

namespace calib::server::auth {

// The roles of a token, each with the rights of the ones before it:
//   kCell      creates sessions; uploads to, and reads, only the sessions it created;
//   kEngineer  also submits and cancels calibrations; reads and writes every session;
//   kAdmin     also registers robot models and deletes sessions.
enum class Role { kCell = 1, kEngineer = 2, kAdmin = 3 };

// "cell", "engineer", "admin".
absl::string_view RoleName(Role role);
// The role named `name` (exact, lower case). InvalidArgument listing the roles otherwise.
absl::StatusOr<Role> ParseRole(absl::string_view name);

// The rule of one RPC.
struct MethodRule {
  // Full gRPC method name, "/calib.v1.SessionService/CreateSession".
  absl::string_view method;
  // The least role that may call it.
  Role min_role;
  // Changes stored state: the call gets an audit log line.
  bool mutating;
};

// Every RPC of the calib.v1 services, one row each (tests check the table against the
// protos' service descriptors), and gRPC's health and reflection methods (any token, when
// they are not open). Methods not in it and not open need kAdmin (fail closed).
absl::Span<const MethodRule> MethodRules();
// The rule of `method` (a full name as above); for an unknown method the fail-closed rule
// {method, kAdmin, true}.
MethodRule RuleFor(absl::string_view method);

// The default of auth_open_methods: health checking and server reflection (probes and
// grpcurl cannot present a token).
std::vector<std::string> DefaultOpenMethods();
// Whether `method` ("/pkg.Service/Method") is covered by an entry of `open_methods`. An
// entry names a whole service ("grpc.health.v1.Health") or one method
// ("grpc.health.v1.Health/Check", with or without the leading '/').
bool IsOpenMethod(absl::string_view method, absl::Span<const std::string> open_methods);

// Whether a token of `role` sees (reads and writes) every session, not only its own.
inline bool SeesAllSessions(Role role) { return role >= Role::kEngineer; }

}  // namespace calib::server::auth

#endif  // CALIB_SERVER_AUTH_POLICY_H_
