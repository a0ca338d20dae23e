// calib.v1.SessionService: calibration sessions (one robot, one jig, its captures).
#ifndef CALIB_SERVER_SESSION_SERVICE_H_
#define CALIB_SERVER_SESSION_SERVICE_H_

#include "calib/v1/session.grpc.pb.h"
#include "server/service_context.h"

namespace calib::server {

class SessionServiceImpl final : public calib::v1::SessionService::Service {
 public:
  explicit SessionServiceImpl(ServiceContext* ctx) : ctx_(ctx) {}
  grpc::Status CreateSession(grpc::ServerContext*, const calib::v1::CreateSessionRequest*,
                             calib::v1::Session*) override;
  grpc::Status GetSession(grpc::ServerContext*, const calib::v1::GetSessionRequest*,
                          calib::v1::Session*) override;
  grpc::Status ListSessions(grpc::ServerContext*, const calib::v1::ListSessionsRequest*,
                            calib::v1::ListSessionsResponse*) override;
  grpc::Status DeleteSession(grpc::ServerContext*, const calib::v1::DeleteSessionRequest*,
                             calib::v1::DeleteSessionResponse*) override;

 private:
  ServiceContext* ctx_;
};

}  // namespace calib::server

#endif  // CALIB_SERVER_SESSION_SERVICE_H_
