// calib.v1.SessionService: calibration sessions (one robot, one jig, its captures).
#include <memory>

#include "calib/base/grpc_status.h"
#include "calib/base/status_macros.h"
#include "calib/feature/jig.h"
#include "calib/v1/session.grpc.pb.h"
#include "server/convert.h"
#include "server/handler.h"
#include "server/services.h"
#include "server/validation.h"

namespace calib::server {
namespace {

namespace v1 = ::calib::v1;

class SessionService final : public v1::SessionService::Service {
 public:
  explicit SessionService(ServiceContext* ctx) : ctx_(ctx) {}

  grpc::Status CreateSession(grpc::ServerContext* context, const v1::CreateSessionRequest* req,
                             v1::Session* resp) override {
    return Serve(*ctx_, context, *req, Access::Any(), [&](const auth::Caller& caller) {
      return AnswerSession(Create(*req, caller.name), resp);
    });
  }

  grpc::Status GetSession(grpc::ServerContext* context, const v1::GetSessionRequest* req,
                          v1::Session* resp) override {
    return Serve(*ctx_, context, *req, Access::Session(req->session_id()),
                 [&] { return AnswerSession(LoadSession(*ctx_->store, req->session_id()), resp); });
  }

  // A cell token's list holds only its own sessions (a page may then be short).
  grpc::Status ListSessions(grpc::ServerContext* context, const v1::ListSessionsRequest* req,
                            v1::ListSessionsResponse* resp) override {
    return Serve(
        *ctx_, context, *req, Access::Any(), [&](const auth::Caller& caller) -> absl::Status {
          ASSIGN_OR_RETURN(const int size, PageSize(req->page_size(), 50, kMaxSessionsPage));
          return FillPage(ctx_->store->ListSessions(size, req->page_token()), resp,
                          [&](const storage::SessionRecord& s) {
                            if (caller.MaySeeSession(s.owner))
                              SessionToProto(s, resp->add_sessions());
                          });
        });
  }

  grpc::Status DeleteSession(grpc::ServerContext* context, const v1::DeleteSessionRequest* req,
                             v1::DeleteSessionResponse*) override {
    return Serve(*ctx_, context, *req, Access::Session(req->session_id()), [&]() -> absl::Status {
      RETURN_IF_ERROR(RequireNonEmpty(req->session_id(), "session_id"));
      return ctx_->store->DeleteSession(req->session_id());
    });
  }

 private:
  static grpc::Status AnswerSession(const absl::StatusOr<storage::SessionRecord>& s,
                                    v1::Session* resp) {
    if (s.ok()) SessionToProto(*s, resp);
    return base::ToGrpcStatus(s.status());
  }

  // `owner`: the creating token's name ("" without authentication).
  absl::StatusOr<storage::SessionRecord> Create(const v1::CreateSessionRequest& req,
                                                const std::string& owner) {
    if (req.robot_model().empty()) {
      return absl::InvalidArgumentError(
          "robot_model is empty: name a robot model (ListRobotModels), e.g. rb5-850");
    }
    ASSIGN_OR_RETURN(const RegisteredModel model, ctx_->robots->Get(req.robot_model()));
    feature::CubeCornerJig jig;
    jig.leg_length_mm = req.jig().leg_length_mm() != 0 ? req.jig().leg_length_mm()
                                                       : ctx_->config.default_jig_leg_length_mm;
    RETURN_IF_ERROR(jig.Validate());
    storage::SessionRecord rec;
    rec.display_name = req.display_name();
    rec.robot_model = req.robot_model();
    rec.joint_count = model.model.num_joints();
    rec.jig_leg_length_mm = jig.leg_length_mm;
    rec.owner = owner;
    return ctx_->store->CreateSession(rec, ctx_->config.max_sessions);
  }

  ServiceContext* ctx_;
};

}  // namespace

std::unique_ptr<grpc::Service> NewSessionService(ServiceContext* ctx) {
  return std::make_unique<SessionService>(ctx);
}

}  // namespace calib::server
