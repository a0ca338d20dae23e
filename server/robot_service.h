// calib.v1.RobotService: the robot models calibd knows (presets + registered model files).
#ifndef CALIB_SERVER_ROBOT_SERVICE_H_
#define CALIB_SERVER_ROBOT_SERVICE_H_

#include "calib/v1/robot.grpc.pb.h"
#include "server/service_context.h"

namespace calib::server {

class RobotServiceImpl final : public calib::v1::RobotService::Service {
 public:
  explicit RobotServiceImpl(ServiceContext* ctx) : ctx_(ctx) {}
  grpc::Status ListRobotModels(grpc::ServerContext*, const calib::v1::ListRobotModelsRequest*,
                               calib::v1::ListRobotModelsResponse*) override;
  grpc::Status GetRobotModel(grpc::ServerContext*, const calib::v1::GetRobotModelRequest*,
                             calib::v1::RobotModel*) override;
  grpc::Status CreateRobotModel(grpc::ServerContext*, const calib::v1::CreateRobotModelRequest*,
                                calib::v1::RobotModel*) override;

 private:
  ServiceContext* ctx_;
};

}  // namespace calib::server

#endif  // CALIB_SERVER_ROBOT_SERVICE_H_
