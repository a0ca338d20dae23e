#include "server/data_dir_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <utility>

#include "absl/strings/cord.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/strip.h"
#include "calib/base/text.h"

namespace calib::server {
namespace {

// The payload that marks DataDirLock's "in use" error (IsDataDirInUse).
constexpr char kInUsePayload[] = "calib.server/data-dir-in-use";

std::string Errno() { return std::strerror(errno); }

// What the holder wrote into the LOCK file ("pid 1234 host cell-pc"), or a note when the
// file is empty (the holder has not written it yet).
std::string ReadHolder(int fd) {
  char buf[256];
  const ssize_t n = ::pread(fd, buf, sizeof(buf) - 1, 0);
  if (n <= 0) return "holder unknown: the LOCK file is empty";
  return base::QuoteForMessage(absl::StripAsciiWhitespace(absl::string_view(buf, n)), 200);
}

std::string ThisHolder() {
  char host[256] = {};
  if (::gethostname(host, sizeof(host) - 1) != 0) std::strcpy(host, "unknown");
  return absl::StrFormat("pid %d host %s\n", ::getpid(), host);
}

}  // namespace

absl::StatusOr<std::unique_ptr<DataDirLock>> DataDirLock::Acquire(const std::string& data_dir) {
  std::string path = (std::filesystem::path(data_dir) / "LOCK").string();
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    return absl::InternalError(absl::StrCat("cannot open the lock file '", path, "': ", Errno()));
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    if (err != EWOULDBLOCK) {
      ::close(fd);
      return absl::InternalError(absl::StrCat("cannot lock '", path, "': ", std::strerror(err)));
    }
    absl::Status in_use = absl::FailedPreconditionError(absl::StrCat(
        "data directory '", data_dir, "' is in use by another calibd (", ReadHolder(fd),
        "; lock file '", path,
        "'): stop that calibd, or give this one another --data-dir; two servers on one "
        "directory would run the same jobs twice"));
    ::close(fd);
    in_use.SetPayload(kInUsePayload, absl::Cord("1"));
    return in_use;
  }
  const std::string holder = ThisHolder();
  if (::ftruncate(fd, 0) != 0 ||
      ::pwrite(fd, holder.data(), holder.size(), 0) != static_cast<ssize_t>(holder.size())) {
    const std::string why = Errno();
    ::close(fd);
    return absl::InternalError(absl::StrCat("cannot write the lock file '", path, "': ", why));
  }
  return std::unique_ptr<DataDirLock>(new DataDirLock(fd, std::move(path)));
}

DataDirLock::~DataDirLock() { ::close(fd_); }

bool IsDataDirInUse(const absl::Status& status) {
  return status.GetPayload(kInUsePayload).has_value();
}

}  // namespace calib::server
