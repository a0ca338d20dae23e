#include "server/access.h"

#include <functional>
#include <string>

#include "calib/base/status_macros.h"
#include "server/auth/auth_interceptor.h"

namespace calib::server {

absl::StatusOr<auth::Caller> CallerOf(const ServiceContext& ctx,
                                      const grpc::ServerContextBase* call) {
  if (ctx.auth == nullptr) return auth::Caller{};
  return ctx.auth->CallerOf(call);
}

absl::Status CheckSessionAccess(const ServiceContext& ctx, const grpc::ServerContextBase* call,
                                const auth::Caller& caller, const storage::SessionRecord& session) {
  if (caller.MaySeeSession(session.owner)) return absl::OkStatus();
  return auth::CheckSessionAccess(caller, session.owner, session.session_id,
                                  ctx.auth != nullptr ? ctx.auth->MethodOf(call) : "");
}

namespace {

// The caller, when it may use the session that `session_of(id)` names (looked up only for
// callers limited to their own sessions, and only for a non-empty id).
absl::StatusOr<auth::Caller> CallerForSessionOf(
    const ServiceContext& ctx, const grpc::ServerContextBase* call, const std::string& id,
    const std::function<absl::StatusOr<std::string>(const std::string&)>& session_of) {
  ASSIGN_OR_RETURN(auth::Caller caller, CallerOf(ctx, call));
  if (auth::SeesAllSessions(caller.role) || id.empty()) return caller;
  ASSIGN_OR_RETURN(const std::string session_id, session_of(id));
  ASSIGN_OR_RETURN(const storage::SessionRecord session, ctx.store->GetSession(session_id));
  RETURN_IF_ERROR(CheckSessionAccess(ctx, call, caller, session));
  return caller;
}

}  // namespace

absl::StatusOr<auth::Caller> CallerForSession(const ServiceContext& ctx,
                                              const grpc::ServerContextBase* call,
                                              const std::string& session_id) {
  return CallerForSessionOf(
      ctx, call, session_id,
      [](const std::string& id) -> absl::StatusOr<std::string> { return id; });
}

absl::StatusOr<auth::Caller> CallerForJob(const ServiceContext& ctx,
                                          const grpc::ServerContextBase* call,
                                          const std::string& job_id) {
  return CallerForSessionOf(ctx, call, job_id,
                            [&](const std::string& id) -> absl::StatusOr<std::string> {
                              ASSIGN_OR_RETURN(const storage::JobRecord job, ctx.store->GetJob(id));
                              return job.session_id;
                            });
}

}  // namespace calib::server
