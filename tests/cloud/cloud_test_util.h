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
#include "support/temp_dir.h"

namespace calib::cloud::test {

// The per-test temporary directory of all tests (tests/support/temp_dir.h).
using ::calib::testing::TempDir;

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

// Point i of XyzRows: (i + 0.5, 0.25 - i, 2 i), exact in float and in 6 decimals.
inline Eigen::Vector3f RowPoint(std::size_t i) {
  const float f = static_cast<float>(i);
  return Eigen::Vector3f(f + 0.5f, 0.25f - f, 2.0f * f);
}

// The data rows of `rows` float x, y, z points RowPoint(0...): packed little-endian
// float32 (binary) or ascii lines "x y z".
inline std::string XyzRows(bool binary, std::size_t rows) {
  std::string s;
  for (std::size_t i = 0; i < rows; ++i) {
    const Eigen::Vector3f p = RowPoint(i);
    for (int a = 0; a < 3; ++a) {
      if (binary) {
        Put<float>(&s, p[a], false);
      } else {
        s += std::to_string(p[a]) + (a == 2 ? "\n" : " ");
      }
    }
  }
  return s;
}

// Makes a scan file whose header declares `declared` float x, y, z points (binary or
// ascii data) followed by XyzRows(binary, rows).
using XyzFileMaker = std::string (*)(bool binary, std::size_t declared, std::size_t rows);

// A header declaring N points with N - 1 rows is "truncated", with N rows reads N, with
// N + 1 rows reads N (the rest is not read), in binary and ascii; binary data one byte
// short of N rows is "truncated". A header declaring 0 points is an empty scan, with or
// without rows after it (a fuzzer found memcpy from a null buffer there, UB that the
// sanitizer builds of this test catch).
inline void ExpectDeclaredCountAgainstRows(XyzFileMaker make, ScanFormat format) {
  constexpr std::size_t kN = 150;
  for (bool binary : {true, false}) {
    SCOPED_TRACE(binary ? "binary" : "ascii");
    for (std::size_t rows : {0, 3}) {
      auto none = ParseScan(make(binary, 0, rows), format, Few());
      ASSERT_FALSE(none.ok()) << rows << " rows";
      EXPECT_NE(none.status().message().find("scan is empty"), std::string::npos) << none.status();
    }
    auto fewer = ParseScan(make(binary, kN, kN - 1), format, Few());
    ASSERT_FALSE(fewer.ok());
    EXPECT_NE(fewer.status().message().find("truncated"), std::string::npos) << fewer.status();
    for (std::size_t rows : {kN, kN + 1}) {
      auto r = ParseScan(make(binary, kN, rows), format, Few());
      ASSERT_TRUE(r.ok()) << r.status() << " with " << rows << " rows";
      ASSERT_EQ(r->size(), kN);
      EXPECT_EQ(r->points[0], RowPoint(0));
      EXPECT_EQ(r->points[kN - 1], RowPoint(kN - 1));
    }
  }
  std::string short_by_one = make(true, kN, kN);
  short_by_one.pop_back();
  auto r = ParseScan(short_by_one, format, Few());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("truncated"), std::string::npos) << r.status();
}

// With max_points = 150, a header declaring 150 points is read, and one declaring 151 is
// rejected from the header, even though a NaN row would leave only 150 finite points.
inline void ExpectDeclaredCountAtMaxPoints(XyzFileMaker make, ScanFormat format) {
  ValidationOptions o = Few();
  o.max_points = 150;
  for (bool binary : {true, false}) {
    SCOPED_TRACE(binary ? "binary" : "ascii");
    auto at = ParseScan(make(binary, 150, 150), format, o);
    ASSERT_TRUE(at.ok()) << at.status();
    EXPECT_EQ(at->size(), 150u);
    std::string over = make(binary, 151, 150);
    over += binary ? std::string(12, '\xff') : std::string("nan nan nan\n");
    auto r = ParseScan(over, format, o);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("declares 151 points"), std::string::npos) << r.status();
  }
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
