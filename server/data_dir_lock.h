// DataDirLock: one calibd per data directory. calibd holds an advisory lock on
// DATA_DIR/LOCK (flock(2), exclusive, as LevelDB and RocksDB lock their directories) for
// as long as it runs; a second calibd on the same directory is refused at startup instead
// of re-running the first one's jobs. The kernel releases the lock when the holder's file
// descriptor closes: on exit, and also after kill -9 or a crash (no stale lock to clean
// up). The LOCK file itself stays; its content ("pid 1234 host cell-pc\n") names the
// current holder for the refusal message.
#ifndef CALIB_SERVER_DATA_DIR_LOCK_H_
#define CALIB_SERVER_DATA_DIR_LOCK_H_

#include <memory>
#include <string>
#include <utility>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace calib::server {

class DataDirLock {
 public:
  // Locks `data_dir` (an existing directory): creates DATA_DIR/LOCK when missing, takes
  // the lock without waiting and writes this process's pid and host name into the file.
  // Errors: FailedPrecondition when another process (or another DataDirLock of this
  // process) holds the lock, naming the directory and the holder's pid and host
  // (IsDataDirInUse() is true for it); Internal when the file cannot be opened, locked or
  // written (with the system's reason).
  static absl::StatusOr<std::unique_ptr<DataDirLock>> Acquire(const std::string& data_dir);

  // Releases the lock (the file is kept).
  ~DataDirLock();
  DataDirLock(const DataDirLock&) = delete;
  DataDirLock& operator=(const DataDirLock&) = delete;

  // DATA_DIR/LOCK.
  const std::string& path() const { return path_; }

 private:
  DataDirLock(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  int fd_;
  std::string path_;
};

// True for the error DataDirLock::Acquire returns when the directory is locked by someone
// else (calibd then exits with code 2, like for a bad flag).
bool IsDataDirInUse(const absl::Status& status);

}  // namespace calib::server

#endif  // CALIB_SERVER_DATA_DIR_LOCK_H_
