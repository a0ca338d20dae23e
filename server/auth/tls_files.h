// The PEM files of calibd's TLS (--tls-cert, --tls-key, --tls-client-ca), read and checked
// with OpenSSL before gRPC sees them, so that a wrong file is reported by name instead of
// as a port that cannot be bound. gRPC-free.
#ifndef CALIB_SERVER_AUTH_TLS_FILES_H_
#define CALIB_SERVER_AUTH_TLS_FILES_H_

#include <string>

#include "absl/status/statusor.h"

namespace calib::server::auth {

struct TlsMaterial {
  std::string cert_chain_pem;  // the server's certificate (then its intermediates)
  std::string private_key_pem;
  std::string client_ca_pem;  // empty: clients are not asked for a certificate
};

// Reads the three files (client_ca_file may be empty) and checks that the certificate file
// holds at least one certificate, the key file a private key that matches it, and the
// client CA file at least one certificate. Errors name the flag and the file:
// NotFound (unreadable), InvalidArgument (not PEM, key does not match).
absl::StatusOr<TlsMaterial> LoadTlsMaterial(const std::string& cert_file,
                                            const std::string& key_file,
                                            const std::string& client_ca_file);

}  // namespace calib::server::auth

#endif  // CALIB_SERVER_AUTH_TLS_FILES_H_
