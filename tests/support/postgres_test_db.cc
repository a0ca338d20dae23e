#include "support/postgres_test_db.h"

#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <pqxx/pqxx>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"

namespace calib::testing {

absl::StatusOr<std::string> PostgresTestUrl() {
  const char* url = std::getenv("CALIB_TEST_POSTGRES_URL");
  if (url == nullptr || *url == '\0') {
    return absl::FailedPreconditionError(
        "CALIB_TEST_POSTGRES_URL is not set: run this test under scripts/with-postgres.sh "
        "(ctest and scripts/test.sh do), e.g. scripts/with-postgres.sh "
        "build/tests/storage/storage_postgres_test");
  }
  return std::string(url);
}

std::string PostgresDatabaseNameFor(const std::string& dir) {
  std::string base = std::filesystem::path(dir).filename().string();
  if (base.empty()) base = "db";
  std::string name = "t_";
  for (const char ch : base) {
    const auto c = static_cast<unsigned char>(ch);
    name.push_back(std::isalnum(c) ? static_cast<char>(std::tolower(c)) : '_');
  }
  return name.substr(0, 60);
}

absl::Status PostgresExec(const std::string& url, const std::string& sql) {
  try {
    pqxx::connection c(url);
    pqxx::nontransaction tx(c);
    tx.exec(sql);
    return absl::OkStatus();
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("postgres test: ", sql, ": ", e.what()));
  }
}

absl::StatusOr<int64_t> PostgresQueryInt(const std::string& url, const std::string& sql) {
  try {
    pqxx::connection c(url);
    pqxx::nontransaction tx(c);
    const pqxx::result r = tx.exec(sql);
    if (r.empty()) return -1;
    return r[0][0].as<int64_t>();
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("postgres test: ", sql, ": ", e.what()));
  }
}

absl::StatusOr<std::string> PostgresTestDatabase(const std::string& name) {
  absl::StatusOr<std::string> base = PostgresTestUrl();
  if (!base.ok()) return base.status();
  absl::StatusOr<int64_t> exists = PostgresQueryInt(
      *base, absl::StrCat("SELECT 1 FROM pg_database WHERE datname = '", name, "'"));
  if (!exists.ok()) return exists.status();
  if (*exists != 1) {
    if (absl::Status s = PostgresExec(*base, absl::StrCat("CREATE DATABASE ", name)); !s.ok()) {
      return s;
    }
  }
  // A later dbname parameter overrides the URI's path.
  return absl::StrCat(*base, base->find('?') == std::string::npos ? "?" : "&", "dbname=", name);
}

}  // namespace calib::testing
