#include "scan_files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "calib/base/file.h"

namespace calib::storage {
namespace {

namespace fs = std::filesystem;

constexpr absl::string_view kSuffix = ".scan";
constexpr int kHexDigits = 16;

std::string Reason(int err) { return std::strerror(err); }

// Closes `fd` when it goes out of scope.
class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }
  // close(2)'s result (a delayed write error shows here).
  int Close() {
    const int rc = ::close(fd_);
    fd_ = -1;
    return rc;
  }

 private:
  int fd_;
};

// fsync of the folder, so that a new (or removed) entry survives a power loss.
absl::Status SyncDir(const std::string& dir) {
  Fd fd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (fd.get() < 0 || ::fsync(fd.get()) != 0) {
    return absl::InternalError(
        absl::StrCat("storage: cannot sync the scan folder '", dir, "': ", Reason(errno)));
  }
  return absl::OkStatus();
}

// The number of a scan file name, or nothing when it is not one.
bool ParseNumber(absl::string_view name, uint64_t* number) {
  if (!IsScanFileName(name)) return false;
  return absl::SimpleHexAtoi(name.substr(0, kHexDigits), number);
}

}  // namespace

bool IsScanFileName(absl::string_view name) {
  if (name.size() != kHexDigits + kSuffix.size() || !absl::EndsWith(name, kSuffix)) return false;
  return std::all_of(name.begin(), name.begin() + kHexDigits,
                     [](char c) { return absl::ascii_isdigit(c) || (c >= 'a' && c <= 'f'); });
}

ScanFiles::ScanFiles(std::string dir, uint64_t first) : dir_(std::move(dir)), next_(first) {}

absl::StatusOr<std::unique_ptr<ScanFiles>> ScanFiles::Open(
    const std::string& dir, const std::unordered_set<std::string>& referenced) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir, ec)) {
    return absl::InternalError(absl::StrCat("storage: cannot create the scan folder '", dir,
                                            "': ", ec ? ec.message() : "not a folder"));
  }
  // Numbers go up from the clock (microseconds) or past the largest name there, whichever
  // is later: a name is never reused, also after a restart with the clock set back.
  uint64_t first = static_cast<uint64_t>(absl::ToUnixMicros(absl::Now()));
  std::vector<std::string> orphans;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    uint64_t n = 0;
    if (!ParseNumber(name, &n)) continue;
    first = std::max(first, n + 1);
    if (referenced.count(name) == 0) orphans.push_back(name);
  }
  if (ec) {
    return absl::InternalError(
        absl::StrCat("storage: cannot list the scan folder '", dir, "': ", ec.message()));
  }
  auto files = std::unique_ptr<ScanFiles>(new ScanFiles(dir, first));
  files->Remove(orphans);
  return files;
}

absl::StatusOr<std::string> ScanFiles::Write(absl::string_view bytes) {
  std::string name;
  std::string path;
  int raw_fd = -1;
  for (int attempt = 0; attempt < 100 && raw_fd < 0; ++attempt) {
    name = absl::StrCat(absl::StrFormat("%016x", next_.fetch_add(1)), kSuffix);
    path = absl::StrCat(dir_, "/", name);
    raw_fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (raw_fd < 0 && errno != EEXIST) break;
  }
  Fd fd(raw_fd);
  if (fd.get() < 0) {
    return absl::InternalError(
        absl::StrCat("storage: cannot create a scan file in '", dir_, "': ", Reason(errno)));
  }
  auto fail = [&](const char* what) {
    const std::string reason = Reason(errno);
    ::unlink(path.c_str());
    return absl::InternalError(
        absl::StrCat("storage: ", what, " scan file '", path, "' failed: ", reason));
  };
  for (size_t done = 0; done < bytes.size();) {
    const ssize_t n = ::write(fd.get(), bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return fail("writing");
    done += static_cast<size_t>(n);
  }
  if (::fdatasync(fd.get()) != 0) return fail("syncing");
  // Out of the page cache once on disk: a scan is read again rarely (re-estimation, an
  // export), and under four concurrent uploads a page cache growing by 10 MB a scan made
  // the same write() ~6x slower (docs/server.md, "Ingest").
  ::posix_fadvise(fd.get(), 0, 0, POSIX_FADV_DONTNEED);
  if (fd.Close() != 0) return fail("closing");
  if (absl::Status s = SyncDir(dir_); !s.ok()) {
    ::unlink(path.c_str());
    return s;
  }
  return name;
}

absl::StatusOr<std::string> ScanFiles::Read(const std::string& name) const {
  if (!IsScanFileName(name)) {
    return absl::DataLossError(
        absl::StrCat("storage: the database names the scan file '", name,
                     "', which is not a scan file name: the database is damaged"));
  }
  absl::StatusOr<std::string> bytes =
      base::ReadFileToString(absl::StrCat(dir_, "/", name), "scan file");
  if (!bytes.ok()) {
    return absl::DataLossError(absl::StrCat(
        bytes.status().message(),
        " (the database names it: was the database restored without its scan folder?)"));
  }
  return bytes;
}

void ScanFiles::Remove(const std::vector<std::string>& names) const {
  for (const std::string& name : names) {
    if (IsScanFileName(name)) ::unlink(absl::StrCat(dir_, "/", name).c_str());
  }
}

}  // namespace calib::storage
