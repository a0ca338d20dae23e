// Private: the SQLite store's raw scans as files in a folder beside the database
// (`calib.db-scans/`), one file per scan holding its encoded bytes (EncodedScan::data; the
// codec and raw size stay in the scans row, which names the file).
//
// Why files: a scan is ~10 MB, a capture row ~1 KB. In the database a scan was copied
// twice into the page cache (into the WAL at commit, into calib.db at the checkpoint),
// and the first copy ran under the store's one writer lock, so four cells uploading at
// once queued behind each other's scans (docs/server.md, "Ingest"). A file is written
// once, before the lock is taken, by as many uploads as run at once; the row that names
// it commits after the file is on disk.
//
// Consistency, as the store's: a scans row names a file that was fully written and
// synced (fdatasync, then the folder's fsync) before the row committed. A file no row
// names (the process died between the two, or a delete's unlink failed) is removed by
// Open, which SQLite's store open runs: one store per database (calibd's data-dir LOCK).
#ifndef CALIB_STORAGE_SRC_SCAN_FILES_H_
#define CALIB_STORAGE_SRC_SCAN_FILES_H_

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_set>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace calib::storage {

class ScanFiles {
 public:
  // The folder `dir` (created when missing, with its parent's permissions), after removing
  // its scan files whose names are not in `referenced` (the names the database holds), in
  // the one listing of the folder that also finds the next free name. Internal when the
  // folder cannot be created, is not a folder or cannot be listed.
  static absl::StatusOr<std::unique_ptr<ScanFiles>> Open(
      const std::string& dir, const std::unordered_set<std::string>& referenced);

  // Writes `bytes` to a new file and syncs it; returns its name (relative to the folder:
  // a [0-9a-f]{16}.scan name never returned before by this folder). Internal (with the
  // system's reason, e.g. the disk is full) when it cannot; nothing is left behind then.
  absl::StatusOr<std::string> Write(absl::string_view bytes);

  // The bytes of the file `name`. DataLoss when it is missing or cannot be read (the
  // database names a scan the folder does not have: restored without its scans?).
  absl::StatusOr<std::string> Read(const std::string& name) const;

  // Removes the files (best effort: one that cannot be removed is left for the next Open).
  void Remove(const std::vector<std::string>& names) const;

 private:
  explicit ScanFiles(std::string dir, uint64_t first);
  std::string dir_;
  std::atomic<uint64_t> next_;  // the next file's number (names are its 16 hex digits)
};

// True for the names ScanFiles::Write gives ([0-9a-f]{16}.scan).
bool IsScanFileName(absl::string_view name);

}  // namespace calib::storage

#endif  // CALIB_STORAGE_SRC_SCAN_FILES_H_
