// What the calib::cloud tests share: a per-test temporary directory, random clouds, byte
// builders independent of the readers' code, and error expectations.
#ifndef CALIB_TESTS_CLOUD_CLOUD_TEST_UTIL_H_
#define CALIB_TESTS_CLOUD_CLOUD_TEST_UTIL_H_

#include <gtest/gtest.h>
#include <stdlib.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <system_error>
#include <vector>

#include "calib/cloud/scan_io.h"

namespace calib::cloud::test {

// A fresh directory of its own (mkdtemp under the system temp dir), removed with
// everything in it when the object goes out of scope: tests running in parallel, in this
// or another checkout, never share a path.
class TempDir {
 public:
  TempDir() {
    std::string tmpl =
        (std::filesystem::temp_directory_path() / "calib-cloud-test-XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) {
      ADD_FAILURE() << "mkdtemp(" << tmpl << ") failed";
    }
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  // The path of `name` inside the directory.
  std::string File(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

// `n` points uniform in [-500, 900)^3 mm.
inline PointCloud RandomCloud(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-500.f, 900.f);
  PointCloud c;
  for (std::size_t i = 0; i < n; ++i) c.points.emplace_back(u(rng), u(rng), u(rng));
  return c;
}

inline void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

inline std::string ReadBytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// Appends a value's bytes in the given byte order (independent of the reader's code).
template <typename T>
void Put(std::string* s, T v, bool big_endian) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big_endian) std::reverse(b, b + sizeof(T));
  s->append(reinterpret_cast<const char*>(b), sizeof(T));
}

// Default options but a single point is enough.
inline ValidationOptions Few() {
  ValidationOptions o;
  o.min_points = 1;
  return o;
}

// `n` points with exactly representable, distinct coordinates.
inline std::vector<Eigen::Vector3d> SomePoints(std::size_t n) {
  std::vector<Eigen::Vector3d> p;
  for (std::size_t i = 0; i < n; ++i) {
    p.emplace_back(0.5 * static_cast<double>(i) - 20.25, 700.0 + 0.125 * static_cast<double>(i),
                   -3.0 * static_cast<double>(i));
  }
  return p;
}

inline void ExpectSameCloud(const PointCloud& a, const PointCloud& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a.points[i], b.points[i]) << "point " << i;
}

// An input that must be rejected, and a part of the message that says why.
struct RejectCase {
  std::string bytes;
  std::string expect;
};

// Each case parsed as `format` is InvalidArgument mentioning its `expect`.
inline void ExpectAllRejected(const std::vector<RejectCase>& cases, ScanFormat format,
                              const ValidationOptions& options = Few()) {
  for (const RejectCase& c : cases) {
    auto r = ParseScan(c.bytes, format, options);
    ASSERT_FALSE(r.ok()) << c.bytes;
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << r.status();
    EXPECT_NE(r.status().message().find(c.expect), std::string::npos)
        << r.status() << "\nexpected to mention: " << c.expect;
  }
}

}  // namespace calib::cloud::test

#endif  // CALIB_TESTS_CLOUD_CLOUD_TEST_UTIL_H_
