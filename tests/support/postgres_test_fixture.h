// The GoogleTest fixture of the PostgreSQL tests (storage, client): a throwaway database
// of each test's own in the cluster of scripts/with-postgres.sh. For test targets that
// link calib_test_postgres and GoogleTest.
#ifndef CALIB_TESTS_SUPPORT_POSTGRES_TEST_FIXTURE_H_
#define CALIB_TESTS_SUPPORT_POSTGRES_TEST_FIXTURE_H_

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "support/postgres_test_db.h"
#include "support/temp_dir.h"

namespace calib::testing {

// Each test gets a fresh directory (root_) and the database named after it (its URL in
// url_). Without the cluster SetUp fails the test, saying how to run it. A subclass's
// SetUp calls this one first (ASSERT_NO_FATAL_FAILURE(PostgresTest::SetUp())).
class PostgresTest : public ::testing::Test {
 protected:
  void SetUp() override {
    absl::StatusOr<std::string> url = PostgresTestDatabase(PostgresDatabaseNameFor(root_.path()));
    ASSERT_TRUE(url.ok()) << url.status();
    url_ = *url;
  }

  // The first column of the first row of `sql` on the test's database (-1 when there is no
  // row); a failing query fails the test and gives -2.
  int64_t QueryInt(const std::string& sql) {
    absl::StatusOr<int64_t> v = PostgresQueryInt(url_, sql);
    EXPECT_TRUE(v.ok()) << v.status();
    return v.ok() ? *v : -2;
  }

  TempDir root_;
  std::string url_;
};

}  // namespace calib::testing

#endif  // CALIB_TESTS_SUPPORT_POSTGRES_TEST_FIXTURE_H_
