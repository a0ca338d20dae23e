// Whether calibd is exposed: a bind address that accepts connections from other hosts,
// and the warnings calibd prints when such a server has no TLS or no authentication.
// gRPC-free.
#ifndef CALIB_SERVER_AUTH_EXPOSURE_H_
#define CALIB_SERVER_AUTH_EXPOSURE_H_

#include <string>
#include <vector>

namespace calib::server::auth {

// Whether `bind` (calibd's --bind) only accepts local connections: 127.0.0.0/8, ::1,
// "localhost". 0.0.0.0 and :: (every interface) are not.
bool IsLoopbackBind(const std::string& bind);

// The warnings for a server bound to `bind`: one when it is not loopback and has no TLS,
// one when it is not loopback and has no token authentication; none on loopback.
std::vector<std::string> ExposureWarnings(const std::string& bind, bool tls, bool auth);

}  // namespace calib::server::auth

#endif  // CALIB_SERVER_AUTH_EXPOSURE_H_
