#include "server/robot_service.h"

#include <vector>

#include "calib/base/grpc_status.h"
#include "calib/base/status_macros.h"
#include "server/convert.h"
#include "server/validation.h"

namespace calib::server {
namespace {

void ToProto(const RegisteredModel& m, calib::v1::RobotModel* out) {
  ModelToProto(m.model, m.builtin, m.description, out);
}

}  // namespace

grpc::Status RobotServiceImpl::ListRobotModels(grpc::ServerContext*,
                                               const calib::v1::ListRobotModelsRequest*,
                                               calib::v1::ListRobotModelsResponse* resp) {
  return base::ToGrpcStatus([&]() -> absl::Status {
    ASSIGN_OR_RETURN(const std::vector<RegisteredModel> all, ctx_->robots->List());
    for (const RegisteredModel& m : all) ToProto(m, resp->add_robot_models());
    return absl::OkStatus();
  }());
}

grpc::Status RobotServiceImpl::GetRobotModel(grpc::ServerContext*,
                                             const calib::v1::GetRobotModelRequest* req,
                                             calib::v1::RobotModel* resp) {
  return base::ToGrpcStatus([&]() -> absl::Status {
    RETURN_IF_ERROR(RequireNonEmpty(req->name(), "name", "ListRobotModels lists the names"));
    ASSIGN_OR_RETURN(const RegisteredModel m, ctx_->robots->Get(req->name()));
    ToProto(m, resp);
    return absl::OkStatus();
  }());
}

grpc::Status RobotServiceImpl::CreateRobotModel(grpc::ServerContext*,
                                                const calib::v1::CreateRobotModelRequest* req,
                                                calib::v1::RobotModel* resp) {
  return base::ToGrpcStatus([&]() -> absl::Status {
    ASSIGN_OR_RETURN(const RegisteredModel m, ctx_->robots->Create(req->name(), req->model_text()));
    ToProto(m, resp);
    return absl::OkStatus();
  }());
}

}  // namespace calib::server
