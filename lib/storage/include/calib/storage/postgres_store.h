// calib::storage PostgreSQL backend: the Store contract (store.h) on a PostgreSQL database,
// for a service whose data lives in a database operators already run. libpqxx stays out of
// this header.
//
// Beyond the Store contract: calls are serialized on one connection per Store (several
// Stores, e.g. several calibd, may share one database); every write is one transaction
// (BEGIN ... COMMIT, READ COMMITTED); migrations run at open under an advisory lock (two
// processes opening at once do not race), each in its own transaction, recorded in table
// schema_version with their own history (kLatestPostgresSchemaVersion). Raw scans use the
// same codec as SQLite (scan_codec.h), stored as bytea.
#ifndef CALIB_STORAGE_POSTGRES_STORE_H_
#define CALIB_STORAGE_POSTGRES_STORE_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "calib/storage/store.h"

namespace calib::storage {

// The newest PostgreSQL schema version this library writes. Version history: 1 the
// tables and columns of SQLite's schema version 4, 2 job leases (ClaimJob), 3 scans
// stored without TOAST compression, 4 SQLite's scan file column (always NULL here), 5 the
// markers of measured captures.
inline constexpr int kLatestPostgresSchemaVersion = 5;

// True when `url` names a PostgreSQL database: it starts with "postgresql://" or
// "postgres://" (the libpq URI schemes).
bool IsPostgresUrl(absl::string_view url);

// Connects to the database at `url` (a libpq URI: postgresql://USER[:PASSWORD]@HOST[:PORT]/
// DATABASE[?host=/socket/dir&...]; the password may also come from ~/.pgpass or PGPASSWORD)
// and migrates it to kLatestPostgresSchemaVersion. Of `options`, busy_timeout_ms becomes
// the lock_timeout and scan_compression_level is used as by SQLite; target_schema_version
// is SQLite's and only validated. Errors (messages name the URL with its password
// replaced by ***): InvalidArgument (options, malformed URL), Unavailable (the server
// cannot be reached or refuses the login), Internal (a migration failed, with
// PostgreSQL's message), FailedPrecondition (schema newer than
// kLatestPostgresSchemaVersion).
absl::StatusOr<std::unique_ptr<Store>> OpenPostgresStore(const std::string& url,
                                                         const OpenOptions& options = {});

}  // namespace calib::storage

#endif  // CALIB_STORAGE_POSTGRES_STORE_H_
