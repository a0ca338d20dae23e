// Reading a whole file into memory for the scan readers. Internal to calib::cloud.
#ifndef CALIB_CLOUD_SRC_FILE_BYTES_H_
#define CALIB_CLOUD_SRC_FILE_BYTES_H_

#include <cstddef>
#include <string>
#include <string_view>

#include "absl/status/status.h"

namespace calib::cloud::internal {

// The bytes of a whole file. A regular file is read with read(2) into an anonymous
// mapping backed by huge pages where the kernel allows (see AdviseHugePages). The file
// itself is deliberately not mapped: a file truncated while mapped would raise SIGBUS
// instead of an error. Other files (pipes, devices) are read into a string.
class FileBytes {
 public:
  FileBytes() = default;
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;
  ~FileBytes();

  // Reads the file at `path`. InvalidArgument "<path>: cannot open: <strerror>", "<path>:
  // read error: ...", or "<path>: the file grew while being read..." (a regular file
  // longer than its size when opened).
  absl::Status Open(const std::string& path);

  // What Open read; valid until this object is destroyed.
  std::string_view view() const;

 private:
  absl::Status Read(int fd, const std::string& path);

  void* map_ = nullptr;
  std::size_t capacity_ = 0;
  std::size_t size_ = 0;
  std::string copy_;
};

}  // namespace calib::cloud::internal

#endif  // CALIB_CLOUD_SRC_FILE_BYTES_H_
