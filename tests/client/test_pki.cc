#include "test_pki.h"

#include <fstream>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "process.h"

namespace calib::testing {
namespace {

constexpr char kOpenssl[] = "/usr/bin/openssl";

absl::Status Run(const std::vector<std::string>& args) {
  const RunResult r = RunProcess(kOpenssl, args, {}, 60);
  if (r.exit_code == 0) return absl::OkStatus();
  return absl::InternalError(
      absl::StrCat("openssl ", absl::StrJoin(args, " "), " exited ", r.exit_code, ": ", r.err));
}

// A self-signed CA certificate and its key.
absl::Status MakeCa(const std::string& cert, const std::string& key, const std::string& cn) {
  return Run({"req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
              "-keyout", key, "-out", cert, "-days", "2", "-subj", "/CN=" + cn});
}

// A key and a certificate for `cn` signed by the CA, with the extensions in `ext`.
absl::Status MakeLeaf(const std::string& dir, const std::string& name, const std::string& cn,
                      const std::string& ext, const std::string& ca_cert,
                      const std::string& ca_key) {
  const std::string base = absl::StrCat(dir, "/", name);
  std::ofstream(base + ".ext") << ext << "\n";
  if (absl::Status s =
          Run({"req", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
               "-keyout", base + ".key", "-out", base + ".csr", "-subj", "/CN=" + cn});
      !s.ok()) {
    return s;
  }
  return Run({"x509", "-req", "-in", base + ".csr", "-CA", ca_cert, "-CAkey", ca_key,
              "-CAcreateserial", "-out", base + ".pem", "-days", "2", "-extfile", base + ".ext"});
}

}  // namespace

absl::StatusOr<TestPki> MakeTestPki(const std::string& dir) {
  TestPki pki;
  pki.ca_cert = dir + "/ca.pem";
  const std::string ca_key = dir + "/ca.key";
  if (absl::Status s = MakeCa(pki.ca_cert, ca_key, "calib-test-ca"); !s.ok()) return s;
  pki.other_ca_cert = dir + "/other-ca.pem";
  if (absl::Status s = MakeCa(pki.other_ca_cert, dir + "/other-ca.key", "calib-other-ca");
      !s.ok()) {
    return s;
  }
  if (absl::Status s = MakeLeaf(dir, "server", "localhost",
                                "subjectAltName=DNS:localhost,IP:127.0.0.1\n"
                                "extendedKeyUsage=serverAuth",
                                pki.ca_cert, ca_key);
      !s.ok()) {
    return s;
  }
  pki.server_cert = dir + "/server.pem";
  pki.server_key = dir + "/server.key";
  if (absl::Status s = MakeLeaf(dir, "client", "cell-07-controller", "extendedKeyUsage=clientAuth",
                                pki.ca_cert, ca_key);
      !s.ok()) {
    return s;
  }
  pki.client_cert = dir + "/client.pem";
  pki.client_key = dir + "/client.key";
  return pki;
}

absl::StatusOr<std::string> ShellSha256(const std::string& text) {
  const RunResult r =
      RunProcess("/bin/sh", {"-c", "printf %s \"$1\" | sha256sum", "sh", text}, {}, 30);
  if (r.exit_code != 0 || r.out.size() < 64) {
    return absl::InternalError(absl::StrCat("sha256sum failed: ", r.err));
  }
  return r.out.substr(0, 64);
}

}  // namespace calib::testing
