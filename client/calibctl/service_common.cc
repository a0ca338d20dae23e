#include "service_common.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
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

absl::StatusOr<calib::v1::Vec3> ParseVec3(const std::string& text, const char* flag) {
  std::vector<double> v;
  for (absl::string_view part : absl::StrSplit(text, ',')) {
    double x = 0;
    if (!absl::SimpleAtod(part, &x) || !std::isfinite(x)) {
      return absl::InvalidArgumentError(
          absl::StrCat(flag, ": '", part, "' is not a number (give x,y,z in mm)"));
    }
    v.push_back(x);
  }
  if (v.size() != 3) {
    return absl::InvalidArgumentError(
        absl::StrCat(flag, " has ", v.size(), " values: give x,y,z in mm"));
  }
  calib::v1::Vec3 out;
  out.set_x(v[0]);
  out.set_y(v[1]);
  out.set_z(v[2]);
  return out;
}

}  // namespace calibctl
