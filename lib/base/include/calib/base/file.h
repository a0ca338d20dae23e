// Reading a whole file into memory, with the error every calib tool gives for it.
#ifndef CALIB_BASE_FILE_H_
#define CALIB_BASE_FILE_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace calib::base {

// The bytes of the file at `path` (binary: no newline translation). A file that cannot be
// opened or read is NotFound "<what> '<path>' cannot be read: <the system's reason>", e.g.
// what = "config file" or "--tls-cert file".
absl::StatusOr<std::string> ReadFileToString(const std::string& path, absl::string_view what);

// Writes `text` to the file at `path`, replacing what it held (binary). When the file
// cannot be created: "cannot write '<path>': <the system's reason>", PermissionDenied when
// the reason is a permission (or a read-only file system), NotFound otherwise (no such
// directory, a directory in the way); Internal "writing '<path>' failed" when the write
// itself fails (e.g. the disk is full).
absl::Status WriteStringToFile(const std::string& path, absl::string_view text);

}  // namespace calib::base

#endif  // CALIB_BASE_FILE_H_
