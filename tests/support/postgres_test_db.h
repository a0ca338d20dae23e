// Throwaway PostgreSQL databases for tests, in the cluster that scripts/with-postgres.sh
// starts (its URL in CALIB_TEST_POSTGRES_URL). Without that variable every call fails
// with a message saying how to run the test: a PostgreSQL test never passes silently.
#ifndef CALIB_TESTS_SUPPORT_POSTGRES_TEST_DB_H_
#define CALIB_TESTS_SUPPORT_POSTGRES_TEST_DB_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace calib::testing {

// CALIB_TEST_POSTGRES_URL; FailedPrecondition naming scripts/with-postgres.sh when unset.
absl::StatusOr<std::string> PostgresTestUrl();

// The URL of database `name` ([a-z0-9_], created empty the first time it is asked for,
// the same database afterwards) in the test cluster.
absl::StatusOr<std::string> PostgresTestDatabase(const std::string& name);

// A database name for a test directory (its last path component, lower case, other
// characters as '_'): one database per test.
std::string PostgresDatabaseNameFor(const std::string& dir);

// Runs `sql` on the database at `url` through its own connection (bypassing the Store).
absl::Status PostgresExec(const std::string& url, const std::string& sql);
// The first column of the first row of `sql` as an integer (-1 when there is no row).
absl::StatusOr<int64_t> PostgresQueryInt(const std::string& url, const std::string& sql);

}  // namespace calib::testing

#endif  // CALIB_TESTS_SUPPORT_POSTGRES_TEST_DB_H_
