// Opening the PostgreSQL store.
#include "calib/storage/postgres_store.h"

#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/match.h"
#include "absl/strings/string_view.h"
#include "calib/base/status_macros.h"
#include "calib/storage/store.h"
#include "postgres_connection.h"
#include "schema.h"
#include "sql_store.h"

namespace calib::storage {
namespace {

// The advisory lock key the migrations run under ("calib" in ASCII).
constexpr char kMigrationLockSql[] = "SELECT pg_advisory_lock(465742668130)";
constexpr char kMigrationUnlockSql[] = "SELECT pg_advisory_unlock(465742668130)";

}  // namespace

bool IsPostgresUrl(absl::string_view url) {
  return absl::StartsWith(url, "postgresql://") || absl::StartsWith(url, "postgres://");
}

absl::StatusOr<std::unique_ptr<Store>> OpenPostgresStore(const std::string& url,
                                                         const OpenOptions& options) {
  RETURN_IF_ERROR(options.Validate());
  ASSIGN_OR_RETURN(std::unique_ptr<PostgresConnection> db,
                   PostgresConnection::Open(url, options.busy_timeout_ms));
  RETURN_IF_ERROR(db->Exec(kMigrationLockSql));
  const absl::Status migrated = MigrateSchema(*db, PostgresMigrations(),
                                              kLatestPostgresSchemaVersion, RedactPostgresUrl(url));
  const absl::Status unlocked = db->Exec(kMigrationUnlockSql);
  RETURN_IF_ERROR(migrated);
  RETURN_IF_ERROR(unlocked);
  // The SQL store reads every column of SQLite's latest schema: PostgreSQL's has them all.
  OpenOptions sql_options = options;
  sql_options.target_schema_version = kLatestSchemaVersion;
  return std::make_unique<SqlStore>(std::move(db), sql_options);
}

}  // namespace calib::storage
