#include "server/session_service.h"

#include "calib/base/grpc_status.h"
#include "calib/base/status_macros.h"
#include "calib/feature/jig.h"
#include "server/convert.h"
#include "server/validation.h"

namespace calib::server {

grpc::Status SessionServiceImpl::CreateSession(grpc::ServerContext*,
                                               const calib::v1::CreateSessionRequest* req,
                                               calib::v1::Session* resp) {
  return base::ToGrpcStatus([&]() -> absl::Status {
    if (req->robot_model().empty()) {
      return absl::InvalidArgumentError(
          "robot_model is empty: name a robot model (ListRobotModels), e.g. rb5-850");
    }
    ASSIGN_OR_RETURN(const RegisteredModel model, ctx_->robots->Get(req->robot_model()));
    feature::CubeCornerJig jig;
    jig.leg_length_mm = req->jig().leg_length_mm() != 0 ? req->jig().leg_length_mm()
                                                        : ctx_->config.default_jig_leg_length_mm;
    RETURN_IF_ERROR(jig.Validate());
    storage::SessionRecord rec;
    rec.display_name = req->display_name();
    rec.robot_model = req->robot_model();
    rec.joint_count = model.model.num_joints();
    rec.jig_leg_length_mm = jig.leg_length_mm;
    ASSIGN_OR_RETURN(const storage::SessionRecord created,
                     ctx_->store->CreateSession(rec, ctx_->config.max_sessions));
    SessionToProto(created, resp);
    return absl::OkStatus();
  }());
}

grpc::Status SessionServiceImpl::GetSession(grpc::ServerContext*,
                                            const calib::v1::GetSessionRequest* req,
                                            calib::v1::Session* resp) {
  return base::ToGrpcStatus([&]() -> absl::Status {
    ASSIGN_OR_RETURN(const storage::SessionRecord s, LoadSession(*ctx_->store, req->session_id()));
    SessionToProto(s, resp);
    return absl::OkStatus();
  }());
}

grpc::Status SessionServiceImpl::ListSessions(grpc::ServerContext*,
                                              const calib::v1::ListSessionsRequest* req,
                                              calib::v1::ListSessionsResponse* resp) {
  return base::ToGrpcStatus([&]() -> absl::Status {
    ASSIGN_OR_RETURN(const int size, PageSize(req->page_size(), 50));
    ASSIGN_OR_RETURN(const storage::Page<storage::SessionRecord> page,
                     ctx_->store->ListSessions(size, req->page_token()));
    for (const storage::SessionRecord& s : page.items) SessionToProto(s, resp->add_sessions());
    resp->set_next_page_token(page.next_page_token);
    return absl::OkStatus();
  }());
}

grpc::Status SessionServiceImpl::DeleteSession(grpc::ServerContext*,
                                               const calib::v1::DeleteSessionRequest* req,
                                               calib::v1::DeleteSessionResponse*) {
  return base::ToGrpcStatus([&]() -> absl::Status {
    RETURN_IF_ERROR(RequireNonEmpty(req->session_id(), "session_id"));
    return ctx_->store->DeleteSession(req->session_id());
  }());
}

}  // namespace calib::server
