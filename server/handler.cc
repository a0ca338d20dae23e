#include "server/handler.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include "absl/strings/strip.h"

namespace calib::server {

absl::StatusOr<auth::Caller> Access::CallerOf(const ServiceContext& ctx,
                                              const grpc::ServerContextBase* call) const {
  switch (kind_) {
    case Kind::kSession:
      return CallerForSession(ctx, call, *id_);
    case Kind::kJob:
      return CallerForJob(ctx, call, *id_);
    case Kind::kAny:
      break;
  }
  return server::CallerOf(ctx, call);
}

std::string MethodOfRequest(const google::protobuf::Message& request) {
  absl::string_view name = request.GetDescriptor()->name();
  absl::ConsumeSuffix(&name, "Request");
  return std::string(name);
}

}  // namespace calib::server
