#include "calib/base/file.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace calib::base {

absl::StatusOr<std::string> ReadFileToString(const std::string& path, absl::string_view what) {
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  if (in) text << in.rdbuf();
  if (!in || in.bad()) {
    const int err = errno;
    return absl::NotFoundError(absl::StrCat(
        what, " '", path, "' cannot be read: ", err != 0 ? std::strerror(err) : "read error"));
  }
  return std::move(text).str();
}

absl::Status WriteStringToFile(const std::string& path, absl::string_view text) {
  errno = 0;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) {
    const int err = errno;
    const std::string message = absl::StrCat(
        "cannot write '", path, "': ", err != 0 ? std::strerror(err) : "cannot create the file");
    return err == EACCES || err == EPERM || err == EROFS ? absl::PermissionDeniedError(message)
                                                         : absl::NotFoundError(message);
  }
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) return absl::InternalError(absl::StrCat("writing '", path, "' failed"));
  return absl::OkStatus();
}

}  // namespace calib::base
