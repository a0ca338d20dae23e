// Test helper: a throwaway certificate authority made with openssl(1) at test time, with a
// server certificate for localhost / 127.0.0.1, a client certificate, and a second,
// unrelated CA (a client that trusts it must fail to verify the server).
#ifndef CALIB_TESTS_CLIENT_TEST_PKI_H_
#define CALIB_TESTS_CLIENT_TEST_PKI_H_

#include <string>

#include "absl/status/statusor.h"

namespace calib::testing {

// Paths of PEM files, all under one directory.
struct TestPki {
  std::string ca_cert;
  std::string server_cert;  // CN=localhost, SAN DNS:localhost, IP:127.0.0.1; signed by ca
  std::string server_key;
  std::string client_cert;  // CN=cell-07-controller, clientAuth; signed by ca
  std::string client_key;
  std::string other_ca_cert;  // a CA that signed nothing here
};

// Makes the files in `dir` (which must exist) with /usr/bin/openssl: P-256 keys, valid for
// two days. Internal with openssl's stderr when a step fails.
absl::StatusOr<TestPki> MakeTestPki(const std::string& dir);

// Hex SHA-256 of `text` by sha256sum(1) (independent of calibd's own hashing).
absl::StatusOr<std::string> ShellSha256(const std::string& text);

}  // namespace calib::testing

#endif  // CALIB_TESTS_CLIENT_TEST_PKI_H_
