// LoadTlsMaterial against certificates made by openssl(1) at test time.
#include "server/auth/tls_files.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "tests/client/process.h"
#include "tests/client/test_pki.h"

namespace calib::server::auth {
namespace {

using ::testing::HasSubstr;

class TlsFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    absl::StatusOr<calib::testing::TestPki> pki = calib::testing::MakeTestPki(dir_.path());
    ASSERT_TRUE(pki.ok()) << pki.status();
    pki_ = *pki;
  }
  calib::testing::TempDir dir_;
  calib::testing::TestPki pki_;
};

TEST_F(TlsFilesTest, ReadsAMatchingCertificateKeyAndClientCa) {
  absl::StatusOr<TlsMaterial> m = LoadTlsMaterial(pki_.server_cert, pki_.server_key, pki_.ca_cert);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_THAT(m->cert_chain_pem, HasSubstr("BEGIN CERTIFICATE"));
  EXPECT_THAT(m->private_key_pem, HasSubstr("PRIVATE KEY"));
  EXPECT_THAT(m->client_ca_pem, HasSubstr("BEGIN CERTIFICATE"));
  absl::StatusOr<TlsMaterial> no_ca = LoadTlsMaterial(pki_.server_cert, pki_.server_key, "");
  ASSERT_TRUE(no_ca.ok()) << no_ca.status();
  EXPECT_TRUE(no_ca->client_ca_pem.empty());
}

TEST_F(TlsFilesTest, AKeyOfAnotherCertificateIsRefusedNamingBothFiles) {
  absl::Status s = LoadTlsMaterial(pki_.server_cert, pki_.client_key, "").status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("--tls-key file '" + pki_.client_key + "'"));
  EXPECT_THAT(s.message(), HasSubstr(pki_.server_cert));
}

TEST_F(TlsFilesTest, MissingOrNonPemFilesNameTheFlag) {
  const std::string junk = dir_.path() + "/junk.pem";
  std::ofstream(junk) << "not a certificate\n";
  absl::Status missing = LoadTlsMaterial(dir_.path() + "/nope.pem", pki_.server_key, "").status();
  EXPECT_EQ(missing.code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(missing.message(), HasSubstr("--tls-cert file"));
  absl::Status bad_cert = LoadTlsMaterial(junk, pki_.server_key, "").status();
  EXPECT_EQ(bad_cert.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(bad_cert.message(), HasSubstr("--tls-cert file '" + junk + "' holds no PEM"));
  // A certificate where the key should be.
  absl::Status bad_key = LoadTlsMaterial(pki_.server_cert, pki_.server_cert, "").status();
  EXPECT_THAT(bad_key.message(), HasSubstr("--tls-key file"));
  absl::Status bad_ca = LoadTlsMaterial(pki_.server_cert, pki_.server_key, junk).status();
  EXPECT_THAT(bad_ca.message(), HasSubstr("--tls-client-ca file '" + junk + "'"));
}

}  // namespace
}  // namespace calib::server::auth
