// Tests of the PLY reader: hand-built files of every encoding, other elements and
// properties, malformed headers with their reasons, declared counts against the data
// present and against max_points, and corruption that must give an error, never a crash.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "calib/cloud/scan_io.h"
#include "cloud_test_util.h"

namespace calib::cloud::test {
namespace {

// A hand-built binary PLY: an element with a list before the vertices, vertices with
// double x, y, z among other properties in a shuffled order, and faces after them.
std::string BinaryPlyWithExtras(bool big_endian, const std::vector<Eigen::Vector3d>& pts) {
  std::string s = "ply\nformat ";
  s += big_endian ? "binary_big_endian" : "binary_little_endian";
  s += " 1.0\ncomment made by hand\nobj_info test\n"
       "element camera 2\nproperty list uchar int ids\nproperty float gain\n"
       "element vertex " +
       std::to_string(pts.size()) +
       "\n"
       "property uchar red\nproperty double z\nproperty short tag\nproperty double x\n"
       "property float confidence\nproperty double y\n"
       "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  // camera 0: 3 ids, camera 1: 0 ids.
  Put<std::uint8_t>(&s, 3, big_endian);
  for (int k = 0; k < 3; ++k) Put<std::int32_t>(&s, k, big_endian);
  Put<float>(&s, 1.5f, big_endian);
  Put<std::uint8_t>(&s, 0, big_endian);
  Put<float>(&s, 2.5f, big_endian);
  for (const auto& p : pts) {
    Put<std::uint8_t>(&s, 200, big_endian);
    Put<double>(&s, p.z(), big_endian);
    Put<std::int16_t>(&s, -7, big_endian);
    Put<double>(&s, p.x(), big_endian);
    Put<float>(&s, 0.9f, big_endian);
    Put<double>(&s, p.y(), big_endian);
  }
  Put<std::uint8_t>(&s, 3, big_endian);
  for (int k = 0; k < 3; ++k) Put<std::int32_t>(&s, k, big_endian);
  return s;
}

TEST(PlyTest, BinaryBothEndiannessesWithOtherElementsAndProperties) {
  const auto pts = SomePoints(150);
  for (bool big : {false, true}) {
    CloudReport r;
    auto c = ParseScan(BinaryPlyWithExtras(big, pts), ScanFormat::kPly, {}, &r);
    ASSERT_TRUE(c.ok()) << c.status();
    ASSERT_EQ(c->size(), pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) {
      ASSERT_EQ(c->points[i], pts[i].cast<float>()) << "big=" << big << " point " << i;
    }
  }
}

// x, y, z of PLY type `name` (C++ type T) in both byte orders: 120 points
// (i % 100, 2, 50 + i % 50), x negated for signed types (all within int8).
template <typename T>
void ExpectCoordinatesOfType(const std::string& name) {
  SCOPED_TRACE(name);
  constexpr bool kSigned = std::is_signed_v<T>;
  for (bool big : {false, true}) {
    std::string s = std::string("ply\nformat ") +
                    (big ? "binary_big_endian" : "binary_little_endian") +
                    " 1.0\nelement vertex 120\nproperty " + name + " x\nproperty " + name +
                    " y\nproperty " + name + " z\nend_header\n";
    for (int i = 0; i < 120; ++i) {
      Put<T>(&s, static_cast<T>(kSigned ? -(i % 100) : i % 100), big);
      Put<T>(&s, static_cast<T>(2), big);
      Put<T>(&s, static_cast<T>(50 + i % 50), big);
    }
    auto c = ParseScan(s, ScanFormat::kPly, Few());
    ASSERT_TRUE(c.ok()) << c.status();
    ASSERT_EQ(c->size(), 120u);
    for (int i : {0, 1, 99, 119}) {
      const float x = static_cast<float>(kSigned ? -(i % 100) : i % 100);
      EXPECT_EQ(c->points[i], Eigen::Vector3f(x, 2, 50 + i % 50))
          << "big=" << big << " point " << i;
    }
  }
}

TEST(PlyTest, EveryScalarTypeAsCoordinates) {
  ExpectCoordinatesOfType<std::int8_t>("char");
  ExpectCoordinatesOfType<std::uint8_t>("uchar");
  ExpectCoordinatesOfType<std::int16_t>("short");
  ExpectCoordinatesOfType<std::uint16_t>("uint16");
  ExpectCoordinatesOfType<std::int32_t>("int32");
  ExpectCoordinatesOfType<std::uint32_t>("uint");
  ExpectCoordinatesOfType<float>("float32");
  ExpectCoordinatesOfType<double>("float64");
}

TEST(PlyTest, FixedStrideVertexWithFloatExtras) {
  // Vertex rows of x y z nx ny nz (floats) and an intensity uchar: stride 25.
  std::string s = "ply\nformat binary_little_endian 1.0\nelement vertex 120\n";
  for (const std::string name : {"x", "y", "z", "nx", "ny", "nz"}) {
    s += "property float " + name + "\n";
  }
  s += "property uchar intensity\nend_header\n";
  for (int i = 0; i < 120; ++i) {
    for (float v : {1.0f * i, 2.0f * i, -1.0f * i, 0.f, 0.f, 1.f}) Put<float>(&s, v, false);
    Put<std::uint8_t>(&s, 9, false);
  }
  auto c = ParseScan(s, ScanFormat::kPly, {});
  ASSERT_TRUE(c.ok()) << c.status();
  ASSERT_EQ(c->size(), 120u);
  EXPECT_EQ(c->points[119], Eigen::Vector3f(119, 238, -119));
}

TEST(PlyTest, AsciiWithExtrasCrlfAndNonFinite) {
  // Every line ends in CRLF; a tag row (a list of 4) before the vertices.
  std::string s;
  for (const std::string line :
       {"ply", "format ascii 1.0", "comment hi", "element tag 1", "property list uchar int ids",
        "element vertex 103", "property float x", "property float y", "property float z",
        "property uchar red", "end_header", "4 1 2 3 4"}) {
    s += line + "\r\n";
  }
  for (int i = 0; i < 100; ++i) {
    s += std::to_string(i) + " " + std::to_string(-i) + " +" + std::to_string(2 * i) + ".5 255\r\n";
  }
  s += "nan 1 2 0\r\n1 inf 2 0\r\n1e2 2E1 -3.5e-1 7\r\n";
  CloudReport r;
  auto c = ParseScan(s, ScanFormat::kUnknown, {}, &r);  // sniffed
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(r.format, ScanFormat::kPly);
  EXPECT_EQ(r.points_in, 103u);
  EXPECT_EQ(r.non_finite_dropped, 2u);
  ASSERT_EQ(c->size(), 101u);
  EXPECT_EQ(c->points[5], Eigen::Vector3f(5, -5, 10.5f));
  EXPECT_EQ(c->points[100], Eigen::Vector3f(100, 20, -0.35f));
}

TEST(PlyTest, MalformedHeadersGiveReasons) {
  const std::string ok_tail = "property float x\nproperty float y\nproperty float z\nend_header\n";
  ExpectAllRejected(
      {
          {"ply\nformat ascii 1.0\nelement vertex 3\n", "end_header"},
          {"plx\nformat ascii 1.0\nend_header\n", "first line"},
          {"ply\nelement vertex 1\n" + ok_tail + "1 2 3\n", "format"},
          {"ply\nformat binary_middle_endian 1.0\nelement vertex 1\n" + ok_tail, "unknown format"},
          {"ply\nformat ascii 1.0\nelement vertex -4\n" + ok_tail, "element NAME COUNT"},
          {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n",
           "unknown property type"},
          {"ply\nformat ascii 1.0\nproperty float x\nend_header\n", "before any element"},
          {"ply\nformat ascii 1.0\nelement face 1\nproperty float x\nend_header\n1\n", "vertex"},
          {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float "
           "y\nend_header\n",
           "'z'"},
          {"ply\nformat ascii 1.0\nelement vertex 2\n" + ok_tail + "1 2 3\n4 5\n", "truncated"},
          {"ply\nformat ascii 1.0\nelement vertex 1\n" + ok_tail + "1 2 abc\n", "not a number"},
          {"ply\nformat ascii 1.0\nbogus line\nelement vertex 1\n" + ok_tail, "unknown keyword"},
          {"ply\nformat binary_little_endian 1.0\nelement vertex 1000\n" + ok_tail + "abcdefgh",
           "truncated"},
      },
      ScanFormat::kPly);
}

// A PLY declaring `declared` float x, y, z vertices, holding XyzRows(binary, rows).
std::string XyzPly(bool binary, std::size_t declared, std::size_t rows) {
  return std::string("ply\nformat ") + (binary ? "binary_little_endian" : "ascii") +
         " 1.0\nelement vertex " + std::to_string(declared) +
         "\nproperty float x\nproperty float y\nproperty float z\nend_header\n" +
         XyzRows(binary, rows);
}

TEST(PlyTest, DeclaredVertexCountAgainstRowsPresent) {
  ExpectDeclaredCountAgainstRows(&XyzPly, ScanFormat::kPly);
}

// Vertex rows with a list (walked row by row): x, y, z floats and `tags` as uchar count
// and uchar items, two items per row except the last, which has `last_count` as its
// count and `last_items` items, the end of the file.
std::string PlyWithVertexLists(std::size_t declared, std::size_t rows, int last_count,
                               int last_items) {
  std::string s = "ply\nformat binary_big_endian 1.0\nelement vertex " + std::to_string(declared) +
                  "\nproperty float x\nproperty float y\nproperty float z\n"
                  "property list uchar uchar tags\nend_header\n";
  for (std::size_t i = 0; i < rows; ++i) {
    const bool last = i + 1 == rows;
    for (int a = 0; a < 3; ++a) Put<float>(&s, static_cast<float>(3 * i + a), true);
    Put<std::uint8_t>(&s, static_cast<std::uint8_t>(last ? last_count : 2), true);
    s.append(static_cast<std::size_t>(last ? last_items : 2), '\x07');
  }
  return s;
}

TEST(PlyTest, VertexRowsWithListsAgainstBytesPresent) {
  constexpr std::size_t kN = 120;
  auto fewer = ParseScan(PlyWithVertexLists(kN, kN - 1, 2, 2), ScanFormat::kPly, Few());
  ASSERT_FALSE(fewer.ok());
  EXPECT_NE(fewer.status().message().find("truncated"), std::string::npos) << fewer.status();
  auto exact = ParseScan(PlyWithVertexLists(kN, kN, 2, 2), ScanFormat::kPly, Few());
  ASSERT_TRUE(exact.ok()) << exact.status();
  ASSERT_EQ(exact->size(), kN);
  EXPECT_EQ(exact->points[kN - 1], Eigen::Vector3f(3 * kN - 3, 3 * kN - 2, 3 * kN - 1));
  auto more = ParseScan(PlyWithVertexLists(kN, kN + 1, 2, 2), ScanFormat::kPly, Few());
  ASSERT_TRUE(more.ok()) << more.status();
  EXPECT_EQ(more->size(), kN);
  // The last list exactly reaching the end of the file, and one item past it.
  auto fits = ParseScan(PlyWithVertexLists(kN, kN, 5, 5), ScanFormat::kPly, Few());
  ASSERT_TRUE(fits.ok()) << fits.status();
  EXPECT_EQ(fits->size(), kN);
  auto past = ParseScan(PlyWithVertexLists(kN, kN, 6, 5), ScanFormat::kPly, Few());
  ASSERT_FALSE(past.ok());
  EXPECT_NE(past.status().message().find("does not fit"), std::string::npos) << past.status();
}

TEST(PlyTest, DeclaredCountAtMaxPoints) {
  ExpectDeclaredCountAtMaxPoints(&XyzPly, ScanFormat::kPly);
}

TEST(PlyTest, HugeDeclaredCountIsRejectedBeforeAllocating) {
  const std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 18446744073709551615\n"
      "property float x\nproperty float y\nproperty float z\nend_header\n";
  auto r = ParseScan(s, ScanFormat::kPly, {});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("max_points"), std::string::npos) << r.status();
  // A property-less element with 2^64 - 1 rows before the vertices costs nothing.
  std::string e =
      "ply\nformat ascii 1.0\nelement junk 18446744073709551615\nelement vertex 1\n"
      "property float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n";
  auto one = ParseScan(e, ScanFormat::kPly, Few());
  ASSERT_TRUE(one.ok()) << one.status();
  EXPECT_EQ(one->points[0], Eigen::Vector3f(1, 2, 3));
  // Under max_points but more than the bytes present.
  const std::string t =
      "ply\nformat binary_little_endian 1.0\nelement vertex 40000000\n"
      "property float x\nproperty float y\nproperty float z\nend_header\n" +
      std::string(64, 'a');
  r = ParseScan(t, ScanFormat::kPly, {});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("truncated"), std::string::npos) << r.status();
}

TEST(PlyTest, EveryTruncationIsAnErrorNeverACrash) {
  const std::string full = BinaryPlyWithExtras(false, SomePoints(120));
  ASSERT_TRUE(ParseScan(full, ScanFormat::kPly, {}).ok());
  const std::size_t face_bytes = 1 + 3 * 4;  // the trailing face element is not needed
  for (std::size_t len = 0; len + face_bytes < full.size(); ++len) {
    auto r = ParseScan(full.substr(0, len), ScanFormat::kPly, {});
    ASSERT_FALSE(r.ok()) << "length " << len;
    ASSERT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << len;
  }
  // Ascii truncations: error or (cut inside the last number) a shorter valid value.
  PointCloud c = RandomCloud(120, 6);
  TempDir dir;
  ASSERT_TRUE(WritePly(dir.File("a.ply"), c, false).ok());
  const std::string text = ReadBytes(dir.File("a.ply"));
  for (std::size_t len = 0; len < text.size(); len += 7) {
    auto r = ParseScan(text.substr(0, len), ScanFormat::kPly, {});
    if (r.ok()) {
      EXPECT_EQ(r->size(), 120u);
    }
  }
}

TEST(PlyTest, RandomByteCorruptionNeverCrashes) {
  const std::string full = BinaryPlyWithExtras(true, SomePoints(130));
  std::mt19937_64 rng(11);
  int errors = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string s = full;
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < flips; ++k) {
      // Mostly in the header, where structure lives.
      const std::size_t pos = rng() % 2 ? rng() % 400 : rng() % s.size();
      s[std::min(pos, s.size() - 1)] = static_cast<char>(rng() & 0xff);
    }
    auto r = ParseScan(s, ScanFormat::kPly, Few());
    if (!r.ok()) {
      ++errors;
      EXPECT_FALSE(r.status().message().empty());
    } else {
      EXPECT_LE(r->size(), 130u + 1000u);
    }
  }
  EXPECT_GT(errors, 100);
}

}  // namespace
}  // namespace calib::cloud::test
