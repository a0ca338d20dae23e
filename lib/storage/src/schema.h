// The SQLite schema of the store and its versioned migrations. Internal.
//
// Migration v (1-based) brings the schema from version v-1 to v; each runs in its own
// transaction and adds a row to table schema_version. Migrations are history: a released
// one is never edited, a change is a new one (and kLatestSchemaVersion goes up).
#ifndef CALIB_STORAGE_SRC_SCHEMA_H_
#define CALIB_STORAGE_SRC_SCHEMA_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "sqlite_util.h"

namespace calib::storage {

// The highest version recorded in schema_version (0 for a database without migrations).
// Internal when the table is missing.
absl::StatusOr<int> ReadSchemaVersion(Connection& db);

// Creates schema_version when missing and applies the migrations after the database's
// version up to `target_version`. FailedPrecondition when the database is newer than
// kLatestSchemaVersion; Internal (naming `path` and the version) when a migration fails.
absl::Status MigrateSchema(Connection& db, int target_version, const std::string& path);

}  // namespace calib::storage

#endif  // CALIB_STORAGE_SRC_SCHEMA_H_
