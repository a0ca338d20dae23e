// See file_bytes.h.
#include "file_bytes.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "calib/cloud/huge_pages.h"

namespace calib::cloud::internal {
namespace {

absl::Status ReadError(const std::string& path) {
  return absl::InvalidArgumentError(absl::StrCat(path, ": read error: ", std::strerror(errno)));
}

}  // namespace

FileBytes::~FileBytes() {
  if (map_ != nullptr) ::munmap(map_, capacity_);
}

absl::Status FileBytes::Open(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": cannot open: ", std::strerror(errno)));
  }
  absl::Status status = Read(fd, path);
  ::close(fd);
  return status;
}

std::string_view FileBytes::view() const {
  if (map_ != nullptr) return std::string_view(static_cast<const char*>(map_), size_);
  return copy_;
}

absl::Status FileBytes::Read(int fd, const std::string& path) {
  struct stat st {};
  if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
    capacity_ = static_cast<std::size_t>(st.st_size) + 1;  // +1: a growing file shows
    void* m =
        ::mmap(nullptr, capacity_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (m != MAP_FAILED) {
      map_ = m;
      AdviseHugePages(map_, capacity_);
      char* buf = static_cast<char*>(map_);
      while (size_ < capacity_) {
        const ssize_t n = ::read(fd, buf + size_, capacity_ - size_);
        if (n == 0) break;
        if (n < 0) {
          if (errno == EINTR) continue;
          return ReadError(path);
        }
        size_ += static_cast<std::size_t>(n);
      }
      if (size_ == capacity_) {
        return absl::InvalidArgumentError(absl::StrCat(
            path, ": the file grew while being read; read it again when the writer has finished"));
      }
      return absl::OkStatus();
    }
    capacity_ = 0;
  }
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof(buf));
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      return ReadError(path);
    }
    copy_.append(buf, static_cast<std::size_t>(n));
  }
  return absl::OkStatus();
}

}  // namespace calib::cloud::internal
