// SHA-256 of a byte string as lower-case hex: how --auth-tokens stores tokens.
#ifndef CALIB_SERVER_AUTH_SHA256_H_
#define CALIB_SERVER_AUTH_SHA256_H_

#include <string>

#include "absl/strings/string_view.h"

namespace calib::server::auth {

// The SHA-256 digest of `bytes` (OpenSSL EVP) as 64 lower-case hex digits, e.g.
// Sha256Hex("test") == "9f86d081884c7d659a2feaa0c55ad015a3bf4f1b2b0b822cd15d6c15b0f00a08".
std::string Sha256Hex(absl::string_view bytes);

}  // namespace calib::server::auth

#endif  // CALIB_SERVER_AUTH_SHA256_H_
