// The schemas of the store and their versioned migrations, one list per engine (SQLite:
// schema.cc, PostgreSQL: postgres_schema.cc), and the one migration runner. Internal.
//
// Migration v (1-based) brings the schema from version v-1 to v; each runs in its own
// transaction and adds a row to table schema_version. Migrations are history: a released
// one is never edited, a change is a new one (and the engine's latest version goes up:
// kLatestSchemaVersion, kLatestPostgresSchemaVersion).
#ifndef CALIB_STORAGE_SRC_SCHEMA_H_
#define CALIB_STORAGE_SRC_SCHEMA_H_

#include <span>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "sql_connection.h"

namespace calib::storage {

// The highest version recorded in schema_version (0 for a database without migrations).
// Internal when the table is missing.
absl::StatusOr<int> ReadSchemaVersion(Connection& db);

// migrations[v - 1] brings an engine's schema from version v - 1 to v.
using Migrations = std::span<const char* const>;
Migrations SqliteMigrations();    // kLatestSchemaVersion of them
Migrations PostgresMigrations();  // kLatestPostgresSchemaVersion of them

// Creates schema_version when missing and applies the migrations after the database's
// version up to `target_version` (<= migrations.size()). FailedPrecondition when the
// database is newer than the last migration; Internal (naming `where`, the file or the
// database, and the version) when a migration fails.
absl::Status MigrateSchema(Connection& db, Migrations migrations, int target_version,
                           const std::string& where);

}  // namespace calib::storage

#endif  // CALIB_STORAGE_SRC_SCHEMA_H_
