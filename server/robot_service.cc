// calib.v1.RobotService: the robot models calibd knows (presets + registered model files).
#include <memory>
#include <vector>

#include "calib/base/grpc_status.h"
#include "calib/base/status_macros.h"
#include "calib/v1/robot.grpc.pb.h"
#include "server/convert.h"
#include "server/handler.h"
#include "server/services.h"
#include "server/validation.h"

namespace calib::server {
namespace {

namespace v1 = ::calib::v1;

grpc::Status AnswerModel(const absl::StatusOr<RegisteredModel>& m, v1::RobotModel* resp) {
  if (m.ok()) ModelToProto(m->model, m->builtin, m->description, resp);
  return base::ToGrpcStatus(m.status());
}

class RobotService final : public v1::RobotService::Service {
 public:
  explicit RobotService(ServiceContext* ctx) : ctx_(ctx) {}

  grpc::Status ListRobotModels(grpc::ServerContext* context, const v1::ListRobotModelsRequest* req,
                               v1::ListRobotModelsResponse* resp) override {
    return Serve(*ctx_, context, *req, Access::Any(), [&]() -> absl::Status {
      ASSIGN_OR_RETURN(const std::vector<RegisteredModel> all, ctx_->robots->List());
      for (const RegisteredModel& m : all) (void)AnswerModel(m, resp->add_robot_models());
      return absl::OkStatus();
    });
  }

  grpc::Status GetRobotModel(grpc::ServerContext* context, const v1::GetRobotModelRequest* req,
                             v1::RobotModel* resp) override {
    return Serve(*ctx_, context, *req, Access::Any(), [&] {
      if (absl::Status s = RequireNonEmpty(req->name(), "name", "ListRobotModels lists the names");
          !s.ok()) {
        return base::ToGrpcStatus(s);
      }
      return AnswerModel(ctx_->robots->Get(req->name()), resp);
    });
  }

  grpc::Status CreateRobotModel(grpc::ServerContext* context,
                                const v1::CreateRobotModelRequest* req,
                                v1::RobotModel* resp) override {
    return Serve(*ctx_, context, *req, Access::Any(), [&] {
      if (!req->urdf_text().empty() || !req->base_link().empty() || !req->tip_link().empty()) {
        if (!req->model_text().empty()) {
          return base::ToGrpcStatus(absl::InvalidArgumentError(
              "set either model_text (a model file) or urdf_text (with base_link and tip_link), "
              "not both"));
        }
        return AnswerModel(ctx_->robots->CreateFromUrdf(req->name(), req->urdf_text(),
                                                        req->base_link(), req->tip_link()),
                           resp);
      }
      return AnswerModel(ctx_->robots->Create(req->name(), req->model_text()), resp);
    });
  }

 private:
  ServiceContext* ctx_;
};

}  // namespace

std::unique_ptr<grpc::Service> NewRobotService(ServiceContext* ctx) {
  return std::make_unique<RobotService>(ctx);
}

}  // namespace calib::server
