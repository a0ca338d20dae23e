// The scan writers: PLY (binary little-endian or ascii) and XYZ text. See scan_io.h.
#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "absl/strings/str_cat.h"
#include "binary_scalar.h"
#include "calib/cloud/scan_io.h"

namespace calib::cloud {
namespace {

// A file being written, with errors checked at every step: Write() after a failure does
// nothing, and Close() reports the first failure.
class OutFile {
 public:
  explicit OutFile(const std::string& path)
      : path_(path), f_(std::fopen(path.c_str(), "wb")), open_errno_(f_ == nullptr ? errno : 0) {}
  ~OutFile() {
    if (f_ != nullptr) std::fclose(f_);
  }
  OutFile(const OutFile&) = delete;
  OutFile& operator=(const OutFile&) = delete;

  void Write(const void* data, std::size_t n) {
    if (f_ != nullptr && ok_ && n > 0 && std::fwrite(data, 1, n, f_) != n) ok_ = false;
  }
  void Write(std::string_view s) { Write(s.data(), s.size()); }

  // InvalidArgument when the file could not be created, Internal on a write error.
  absl::Status Close() {
    if (f_ == nullptr) {
      return absl::InvalidArgumentError(
          absl::StrCat("cannot write ", path_, ": ", std::strerror(open_errno_)));
    }
    const int rc = std::fclose(f_);
    f_ = nullptr;
    if (!ok_ || rc != 0) {
      return absl::InternalError(
          absl::StrCat("error writing ", path_, " (disk full or I/O error)"));
    }
    return absl::OkStatus();
  }

 private:
  std::string path_;
  std::FILE* f_;
  int open_errno_;
  bool ok_ = true;
};

// The shortest decimal that reads back to the same float.
void AppendFloat(float v, std::string* s) {
  char buf[32];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), v);
  if (ec != std::errc()) {
    s->append("nan");
    return;
  }
  s->append(buf, ptr);
}

// "x y z\n" for points [begin, end).
std::string XyzLines(const PointCloud& cloud, std::size_t begin, std::size_t end) {
  std::string s;
  s.reserve((end - begin) * 30);
  for (std::size_t i = begin; i < end; ++i) {
    const Eigen::Vector3f& p = cloud.points[i];
    AppendFloat(p.x(), &s);
    s.push_back(' ');
    AppendFloat(p.y(), &s);
    s.push_back(' ');
    AppendFloat(p.z(), &s);
    s.push_back('\n');
  }
  return s;
}

// Writes the points as text lines, in chunks, and closes the file.
absl::Status WriteTextAndClose(OutFile& f, const PointCloud& cloud) {
  constexpr std::size_t kChunk = 1 << 16;
  for (std::size_t b = 0; b < cloud.size(); b += kChunk) {
    f.Write(XyzLines(cloud, b, std::min(cloud.size(), b + kChunk)));
  }
  return f.Close();
}

}  // namespace

absl::Status WritePly(const std::string& path, const PointCloud& cloud, bool binary) {
  OutFile f(path);
  f.Write(absl::StrCat("ply\nformat ", binary ? "binary_little_endian" : "ascii",
                       " 1.0\ncomment calib scan, millimetres\nelement vertex ", cloud.size(),
                       "\nproperty float x\nproperty float y\nproperty float z\nend_header\n"));
  if (!binary) return WriteTextAndClose(f, cloud);
  if (internal::kHostLittleEndian) {
    f.Write(cloud.points.data(), cloud.size() * 12);
  } else {
    std::vector<unsigned char> le(cloud.size() * 12);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      for (int a = 0; a < 3; ++a) {
        unsigned char b[4];
        std::memcpy(b, &cloud.points[i][a], 4);
        std::reverse(b, b + 4);
        std::memcpy(&le[i * 12 + a * 4], b, 4);
      }
    }
    f.Write(le.data(), le.size());
  }
  return f.Close();
}

absl::Status WriteXyz(const std::string& path, const PointCloud& cloud) {
  OutFile f(path);
  return WriteTextAndClose(f, cloud);
}

}  // namespace calib::cloud
