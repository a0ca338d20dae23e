// calib::storage SQLite backend: one database file (WAL mode, foreign keys on) behind the
// Store interface. SQLite itself stays out of this header.
//
// Beyond the Store contract: calls are serialized on one connection; every write runs in
// BEGIN IMMEDIATE ... COMMIT; migrations run at open, each in its own transaction, and are
// recorded in table schema_version.
#ifndef CALIB_STORAGE_SQLITE_STORE_H_
#define CALIB_STORAGE_SQLITE_STORE_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "calib/storage/store.h"

namespace calib::storage {

// Opens (creating when missing) the SQLite database at `path` and migrates it to
// options.target_schema_version. ":memory:" is a private in-memory database. Errors:
// InvalidArgument (options), Internal (cannot open / not a database / migration failed,
// with SQLite's message), FailedPrecondition (schema newer than kLatestSchemaVersion).
//
// Raw scans (schema version >= kScanFilesSchemaVersion, not ":memory:") are files in the
// folder ScanFolderOf(path), created beside the database: a backup or a move takes both.
// Open removes the files of that folder that no capture names.
absl::StatusOr<std::unique_ptr<Store>> OpenSqliteStore(const std::string& path,
                                                       const OpenOptions& options = {});

// The folder of the raw scans of the SQLite database at `database_path`: "<path>-scans"
// (beside calib.db's -wal and -shm files).
std::string ScanFolderOf(const std::string& database_path);

}  // namespace calib::storage

#endif  // CALIB_STORAGE_SQLITE_STORE_H_
