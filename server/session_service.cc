// calib.v1.SessionService: calibration sessions (one robot, one jig, its captures).
#include <memory>

#include "calib/base/grpc_status.h"
#include "calib/base/status_macros.h"
#include "calib/feature/jig.h"
#include "calib/v1/session.grpc.pb.h"
#include "server/convert.h"
#include "server/services.h"
#include "server/validation.h"

namespace calib::server {
namespace {

namespace v1 = ::calib::v1;

class SessionService final : public v1::SessionService::Service {
 public:
  explicit SessionService(ServiceContext* ctx) : ctx_(ctx) {}

  grpc::Status CreateSession(grpc::ServerContext*, const v1::CreateSessionRequest* req,
                             v1::Session* resp) override {
    return AnswerSession(Create(*req), resp);
  }

  grpc::Status GetSession(grpc::ServerContext*, const v1::GetSessionRequest* req,
                          v1::Session* resp) override {
    return AnswerSession(LoadSession(*ctx_->store, req->session_id()), resp);
  }

  grpc::Status ListSessions(grpc::ServerContext*, const v1::ListSessionsRequest* req,
                            v1::ListSessionsResponse* resp) override {
    absl::StatusOr<int> size = PageSize(req->page_size(), 50);
    if (!size.ok()) return base::ToGrpcStatus(size.status());
    return base::ToGrpcStatus(FillPage(
        ctx_->store->ListSessions(*size, req->page_token()), resp,
        [&](const storage::SessionRecord& s) { SessionToProto(s, resp->add_sessions()); }));
  }

  grpc::Status DeleteSession(grpc::ServerContext*, const v1::DeleteSessionRequest* req,
                             v1::DeleteSessionResponse*) override {
    absl::Status s = RequireNonEmpty(req->session_id(), "session_id");
    if (s.ok()) s = ctx_->store->DeleteSession(req->session_id());
    return base::ToGrpcStatus(s);
  }

 private:
  static grpc::Status AnswerSession(const absl::StatusOr<storage::SessionRecord>& s,
                                    v1::Session* resp) {
    if (s.ok()) SessionToProto(*s, resp);
    return base::ToGrpcStatus(s.status());
  }

  absl::StatusOr<storage::SessionRecord> Create(const v1::CreateSessionRequest& req) {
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
    return ctx_->store->CreateSession(rec, ctx_->config.max_sessions);
  }

  ServiceContext* ctx_;
};

}  // namespace

std::unique_ptr<grpc::Service> NewSessionService(ServiceContext* ctx) {
  return std::make_unique<SessionService>(ctx);
}

}  // namespace calib::server
