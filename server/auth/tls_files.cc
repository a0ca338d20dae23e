#include "server/auth/tls_files.h"

#include <openssl/bio.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/x509.h>

#include <memory>

#include "absl/strings/str_cat.h"
#include "calib/base/file.h"
#include "calib/base/status_macros.h"

namespace calib::server::auth {
namespace {

struct BioFree {
  void operator()(BIO* b) const { BIO_free(b); }
};
struct X509Free {
  void operator()(X509* x) const { X509_free(x); }
};
struct KeyFree {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};
using Bio = std::unique_ptr<BIO, BioFree>;

// No passphrase: an encrypted key fails instead of prompting on the terminal.
int NoPassphrase(char*, int, int, void*) { return 0; }

Bio MemoryBio(const std::string& pem) {
  return Bio(BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())));
}

// The first certificate of `pem`, or InvalidArgument naming flag and file.
absl::StatusOr<std::unique_ptr<X509, X509Free>> FirstCertificate(const std::string& pem,
                                                                 const std::string& flag,
                                                                 const std::string& path) {
  Bio bio = MemoryBio(pem);
  std::unique_ptr<X509, X509Free> cert(
      PEM_read_bio_X509(bio.get(), nullptr, NoPassphrase, nullptr));
  if (cert == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(
        flag, " file '", path, "' holds no PEM certificate ('-----BEGIN CERTIFICATE-----')"));
  }
  return cert;
}

}  // namespace

absl::StatusOr<TlsMaterial> LoadTlsMaterial(const std::string& cert_file,
                                            const std::string& key_file,
                                            const std::string& client_ca_file) {
  TlsMaterial m;
  ASSIGN_OR_RETURN(m.cert_chain_pem, base::ReadFileToString(cert_file, "--tls-cert file"));
  ASSIGN_OR_RETURN(m.private_key_pem, base::ReadFileToString(key_file, "--tls-key file"));
  ASSIGN_OR_RETURN(auto cert, FirstCertificate(m.cert_chain_pem, "--tls-cert", cert_file));
  Bio key_bio = MemoryBio(m.private_key_pem);
  std::unique_ptr<EVP_PKEY, KeyFree> key(
      PEM_read_bio_PrivateKey(key_bio.get(), nullptr, NoPassphrase, nullptr));
  if (key == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat("--tls-key file '", key_file,
                     "' holds no unencrypted PEM private key ('-----BEGIN PRIVATE KEY-----')"));
  }
  if (X509_check_private_key(cert.get(), key.get()) != 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--tls-key file '", key_file, "' is not the key of the certificate in '", cert_file, "'"));
  }
  if (!client_ca_file.empty()) {
    ASSIGN_OR_RETURN(m.client_ca_pem,
                     base::ReadFileToString(client_ca_file, "--tls-client-ca file"));
    RETURN_IF_ERROR(FirstCertificate(m.client_ca_pem, "--tls-client-ca", client_ca_file).status());
  }
  return m;
}

}  // namespace calib::server::auth
