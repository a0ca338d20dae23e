// Opening the SQLite store.
#include "calib/storage/sqlite_store.h"

#include <memory>
#include <string>
#include <unordered_set>
#include <vector>

#include "absl/status/statusor.h"
#include "calib/base/status_macros.h"
#include "calib/storage/store.h"
#include "scan_files.h"
#include "schema.h"
#include "sql_store.h"
#include "sqlite_util.h"

namespace calib::storage {

std::string ScanFolderOf(const std::string& database_path) { return database_path + "-scans"; }

absl::StatusOr<std::unique_ptr<Store>> OpenSqliteStore(const std::string& path,
                                                       const OpenOptions& options) {
  RETURN_IF_ERROR(options.Validate());
  ASSIGN_OR_RETURN(std::unique_ptr<SqliteConnection> db,
                   SqliteConnection::Open(path, options.busy_timeout_ms));
  RETURN_IF_ERROR(MigrateSchema(*db, SqliteMigrations(), options.target_schema_version, path));
  RETURN_IF_ERROR(db->StartBackgroundCheckpoints(path));
  std::unique_ptr<ScanFiles> scan_files;
  if (path != ":memory:" && options.target_schema_version >= kScanFilesSchemaVersion) {
    // The names the rows hold: any other scan file there was left by a stop between a
    // scan's file and its row, and goes.
    ASSIGN_OR_RETURN(Stmt s,
                     db->Prepare("SELECT file_name FROM scans WHERE file_name IS NOT NULL"));
    ASSIGN_OR_RETURN(const std::vector<std::string> named, ReadAll<std::string>(s, FirstText));
    ASSIGN_OR_RETURN(scan_files,
                     ScanFiles::Open(ScanFolderOf(path),
                                     std::unordered_set<std::string>(named.begin(), named.end())));
  }
  return std::make_unique<SqlStore>(std::move(db), options, std::move(scan_files));
}

absl::StatusOr<std::unique_ptr<Store>> Store::Open(const std::string& path,
                                                   const OpenOptions& options) {
  return OpenSqliteStore(path, options);
}

}  // namespace calib::storage
