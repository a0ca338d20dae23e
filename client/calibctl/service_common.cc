#include "service_common.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "absl/time/time.h"

namespace calibctl {

absl::StatusOr<calib::client::Client> ConnectClient(const Context& ctx) {
  calib::client::ConnectionOptions options;
  options.call_timeout = absl::Seconds(ctx.timeout_s);
  options.connect_timeout = std::min(absl::Seconds(ctx.timeout_s), absl::Seconds(10));
  options.tls_ca_file = ctx.tls_ca;
  options.tls_client_cert_file = ctx.tls_cert;
  options.tls_client_key_file = ctx.tls_key;
  options.tls_server_name = ctx.tls_server_name;
  options.token = ctx.token;
  return calib::client::Client::Connect(ctx.server, options);
}

std::string TimestampText(const google::protobuf::Timestamp& t) {
  if (t.seconds() == 0 && t.nanos() == 0) return "-";
  return absl::FormatTime("%Y-%m-%d %H:%M:%S", absl::FromUnixSeconds(t.seconds()),
                          absl::UTCTimeZone());
}

std::string Vec3Text(const calib::v1::Vec3& v, int digits) {
  return absl::StrCat(Fixed(v.x(), digits), " ", Fixed(v.y(), digits), " ", Fixed(v.z(), digits));
}

}  // namespace calibctl
