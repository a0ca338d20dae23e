#include "server/access.h"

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

absl::StatusOr<auth::Caller> CallerForSession(const ServiceContext& ctx,
                                              const grpc::ServerContextBase* call,
                                              const std::string& session_id) {
  ASSIGN_OR_RETURN(auth::Caller caller, CallerOf(ctx, call));
  if (auth::SeesAllSessions(caller.role) || session_id.empty()) return caller;
  ASSIGN_OR_RETURN(const storage::SessionRecord session, ctx.store->GetSession(session_id));
  RETURN_IF_ERROR(CheckSessionAccess(ctx, call, caller, session));
  return caller;
}

absl::StatusOr<auth::Caller> CallerForJob(const ServiceContext& ctx,
                                          const grpc::ServerContextBase* call,
                                          const std::string& job_id) {
  ASSIGN_OR_RETURN(auth::Caller caller, CallerOf(ctx, call));
  if (auth::SeesAllSessions(caller.role) || job_id.empty()) return caller;
  ASSIGN_OR_RETURN(const storage::JobRecord job, ctx.store->GetJob(job_id));
  return CallerForSession(ctx, call, job.session_id);
}

}  // namespace calib::server
