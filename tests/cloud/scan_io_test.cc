// Tests of scan I/O: round trips, hand-built files of every encoding, validation counts,
// and malformed input (every truncation, byte flips, lying headers) that must give an error
// and never crash.
#include "calib/cloud/scan_io.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>

namespace calib::cloud {
namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    path_ =
        fs::temp_directory_path() /
        ("calib_cloud_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string File(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

PointCloud RandomCloud(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-500.f, 900.f);
  PointCloud c;
  for (std::size_t i = 0; i < n; ++i) c.points.emplace_back(u(rng), u(rng), u(rng));
  return c;
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string ReadBytes(const std::string& path) {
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

ValidationOptions Few() {
  ValidationOptions o;
  o.min_points = 1;
  return o;
}

void ExpectSameCloud(const PointCloud& a, const PointCloud& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a.points[i], b.points[i]) << "point " << i;
}

TEST(ScanFormatTest, NamesAndExtensions) {
  EXPECT_EQ(ScanFormatFromName("PLY"), ScanFormat::kPly);
  EXPECT_EQ(ScanFormatFromName("pcd"), ScanFormat::kPcd);
  EXPECT_EQ(ScanFormatFromName("txt"), ScanFormat::kXyz);
  EXPECT_EQ(ScanFormatFromName("stl"), ScanFormat::kUnknown);
  EXPECT_STREQ(ScanFormatName(ScanFormat::kPcd), "pcd");
  EXPECT_EQ(ScanFormatFromPath("/a/b/scan.PLY"), ScanFormat::kPly);
  EXPECT_EQ(ScanFormatFromPath("x.asc"), ScanFormat::kXyz);
  EXPECT_EQ(ScanFormatFromPath("x.pcd"), ScanFormat::kPcd);
  EXPECT_EQ(ScanFormatFromPath("x"), ScanFormat::kUnknown);
}

TEST(ValidateCloudTest, DropsAndCountsNonFinite) {
  PointCloud c = RandomCloud(200, 1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  c.points[3].x() = nan;
  c.points[10].z() = inf;
  c.points[11].y() = -inf;
  c.points[199] = Eigen::Vector3f::Constant(nan);
  PointCloud expected;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (i != 3 && i != 10 && i != 11 && i != 199) expected.points.push_back(c.points[i]);
  }
  CloudReport r;
  ASSERT_TRUE(ValidateCloud(c, {}, &r).ok());
  EXPECT_EQ(r.points_in, 200u);
  EXPECT_EQ(r.non_finite_dropped, 4u);
  EXPECT_EQ(r.points_kept, 196u);
  ExpectSameCloud(c, expected);  // order kept
}

TEST(ValidateCloudTest, RejectsWithReasons) {
  PointCloud empty;
  absl::Status s = ValidateCloud(empty, {});
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("empty"), std::string::npos);

  PointCloud few = RandomCloud(12, 2);
  s = ValidateCloud(few, {});
  EXPECT_NE(s.message().find("12 finite points"), std::string::npos) << s;
  EXPECT_NE(s.message().find("100"), std::string::npos);

  PointCloud far = RandomCloud(150, 3);
  far.points[17].y() = -3.2e7f;
  s = ValidateCloud(far, {});
  EXPECT_NE(s.message().find("point 17"), std::string::npos) << s;

  PointCloud many = RandomCloud(150, 4);
  ValidationOptions o;
  o.max_points = 120;
  s = ValidateCloud(many, o);
  EXPECT_NE(s.message().find("max_points"), std::string::npos) << s;

  ValidationOptions bad;
  bad.min_points = 10;
  bad.max_points = 5;
  EXPECT_NE(bad.Validate().message().find("min_points"), std::string::npos);
  bad = ValidationOptions();
  bad.max_abs_coordinate_mm = -1;
  EXPECT_NE(bad.Validate().message().find("max_abs_coordinate_mm"), std::string::npos);
}

TEST(CloudFromPackedXyzTest, CopiesAndValidates) {
  std::vector<float> buf;
  for (int i = 0; i < 300; ++i) buf.push_back(static_cast<float>(i) * 0.25f);
  buf[4] = std::numeric_limits<float>::quiet_NaN();  // point 1
  CloudReport r;
  auto c = CloudFromPackedXyz(buf.data(), 100, Few(), &r);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(r.non_finite_dropped, 1u);
  ASSERT_EQ(c->size(), 99u);
  EXPECT_EQ(c->points[0], Eigen::Vector3f(0, 0.25f, 0.5f));
  EXPECT_EQ(c->points[1], Eigen::Vector3f(1.5f, 1.75f, 2.0f));  // point 2
  EXPECT_FALSE(CloudFromPackedXyz(nullptr, 10, {}).ok());
  EXPECT_FALSE(CloudFromPackedXyz(buf.data(), 50, {}).ok());  // below min_points
}

TEST(PlyTest, BinaryAndAsciiRoundTripsAreExact) {
  TempDir dir;
  PointCloud c = RandomCloud(5000, 5);
  c.points[7] = Eigen::Vector3f(1e-30f, -0.0f, 123456.789f / 1000.f);
  for (bool binary : {true, false}) {
    const std::string path = dir.File(binary ? "b.ply" : "a.ply");
    ASSERT_TRUE(WritePly(path, c, binary).ok());
    CloudReport r;
    auto back = ReadScan(path, {}, &r);
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_EQ(r.format, ScanFormat::kPly);
    EXPECT_EQ(r.points_in, 5000u);
    ExpectSameCloud(*back, c);
  }
  // Binary layout: exactly header + 12 bytes per point.
  const std::string bytes = ReadBytes(dir.File("b.ply"));
  const std::size_t body = bytes.find("end_header\n") + 11;
  EXPECT_EQ(bytes.size() - body, 5000u * 12);
}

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

std::vector<Eigen::Vector3d> SomePoints(std::size_t n) {
  std::vector<Eigen::Vector3d> p;
  for (std::size_t i = 0; i < n; ++i) {
    p.emplace_back(0.5 * i - 20.25, 700.0 + 0.125 * i, -3.0 * i);
  }
  return p;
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

TEST(PlyTest, FixedStrideVertexWithFloatExtras) {
  // Vertex rows of x y z nx ny nz (floats) and an intensity uchar: stride 25.
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 120\nproperty float x\n"
      "property float y\nproperty float z\nproperty float nx\nproperty float ny\n"
      "property float nz\nproperty uchar intensity\nend_header\n";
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
  std::string s =
      "ply\r\nformat ascii 1.0\r\ncomment hi\r\nelement tag 1\r\nproperty list uchar int ids\r\n"
      "element vertex 103\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\n"
      "property uchar red\r\nend_header\r\n4 1 2 3 4\r\n";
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
  struct Case {
    std::string bytes;
    std::string expect;
  };
  const std::string ok_tail = "property float x\nproperty float y\nproperty float z\nend_header\n";
  const std::vector<Case> cases = {
      {"ply\nformat ascii 1.0\nelement vertex 3\n", "end_header"},
      {"plx\nformat ascii 1.0\nend_header\n", "first line"},
      {"ply\nelement vertex 1\n" + ok_tail + "1 2 3\n", "format"},
      {"ply\nformat binary_middle_endian 1.0\nelement vertex 1\n" + ok_tail, "unknown format"},
      {"ply\nformat ascii 1.0\nelement vertex -4\n" + ok_tail, "element NAME COUNT"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n",
       "unknown property type"},
      {"ply\nformat ascii 1.0\nproperty float x\nend_header\n", "before any element"},
      {"ply\nformat ascii 1.0\nelement face 1\nproperty float x\nend_header\n1\n", "vertex"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n",
       "'z'"},
      {"ply\nformat ascii 1.0\nelement vertex 2\n" + ok_tail + "1 2 3\n4 5\n", "truncated"},
      {"ply\nformat ascii 1.0\nelement vertex 1\n" + ok_tail + "1 2 abc\n", "not a number"},
      {"ply\nformat ascii 1.0\nbogus line\nelement vertex 1\n" + ok_tail, "unknown keyword"},
      {"ply\nformat binary_little_endian 1.0\nelement vertex 1000\n" + ok_tail + "abcdefgh",
       "truncated"},
  };
  for (const Case& c : cases) {
    auto r = ParseScan(c.bytes, ScanFormat::kPly, Few());
    ASSERT_FALSE(r.ok()) << c.bytes;
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(r.status().message().find(c.expect), std::string::npos)
        << r.status() << "\nexpected to mention: " << c.expect;
  }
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

TEST(XyzTest, RoundTripAndTolerantSyntax) {
  TempDir dir;
  PointCloud c = RandomCloud(3000, 7);
  const std::string path = dir.File("s.xyz");
  ASSERT_TRUE(WriteXyz(path, c).ok());
  CloudReport r;
  auto back = ReadScan(path, {}, &r);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(r.format, ScanFormat::kXyz);
  ExpectSameCloud(*back, c);

  std::string s = "# x y z r g b\n\n";
  for (int i = 0; i < 100; ++i) {
    s += std::to_string(i) + "," + std::to_string(i + 1) + ";\t" + std::to_string(i + 2) +
         " 255 0 0   # trailing comment\r\n";
  }
  s += "nan 0 0\n";
  auto t = ParseScan(s, ScanFormat::kXyz, {}, &r);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(r.points_in, 101u);
  EXPECT_EQ(r.non_finite_dropped, 1u);
  EXPECT_EQ(t->points[42], Eigen::Vector3f(42, 43, 44));
}

TEST(XyzTest, BadLinesNameTheLine) {
  auto r = ParseScan("1 2 3\n4 5 6\nx y z\n", ScanFormat::kXyz, Few());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("line 3"), std::string::npos) << r.status();
  r = ParseScan("1 2 3\n4 5\n", ScanFormat::kXyz, Few());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("line 2 has 2"), std::string::npos) << r.status();
  r = ParseScan("# nothing\n\n", ScanFormat::kXyz, Few());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("empty"), std::string::npos) << r.status();
}

// PCD written by hand: organized ascii with NaN points, binary with extra fields, and a
// lying header.
TEST(PcdTest, HandWrittenAsciiAndBinary) {
  std::string a =
      "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb\n"
      "SIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 11\nHEIGHT 10\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 110\nDATA ascii\n";
  for (int i = 0; i < 110; ++i) {
    if (i % 10 == 3) {
      a += "nan nan nan 0\n";
    } else {
      a += std::to_string(i) + " 1.25 -" + std::to_string(i) + " 4278190080\n";
    }
  }
  CloudReport r;
  auto c = ParseScan(a, ScanFormat::kUnknown, Few(), &r);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(r.format, ScanFormat::kPcd);
  EXPECT_EQ(r.points_in, 110u);
  EXPECT_EQ(r.non_finite_dropped, 11u);
  EXPECT_EQ(c->points[0], Eigen::Vector3f(0, 1.25f, 0));
  EXPECT_EQ(c->points[3], Eigen::Vector3f(4, 1.25f, -4));

  // Binary: an 'intensity' first, normals with COUNT 3, double x, y, z.
  std::string b =
      "VERSION .7\nFIELDS intensity x y z normal\nSIZE 2 8 8 8 4\nTYPE U F F F F\n"
      "COUNT 1 1 1 1 3\nWIDTH 100\nHEIGHT 1\nPOINTS 100\nDATA binary\n";
  for (int i = 0; i < 100; ++i) {
    Put<std::uint16_t>(&b, 7, false);
    Put<double>(&b, 0.5 * i, false);
    Put<double>(&b, -0.25 * i, false);
    Put<double>(&b, 700.0 + i, false);
    for (int k = 0; k < 3; ++k) Put<float>(&b, 0.f, false);
  }
  auto d = ParseScan(b, ScanFormat::kPcd, {});
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(d->size(), 100u);
  EXPECT_EQ(d->points[99], Eigen::Vector3f(49.5f, -24.75f, 799.f));
  // Every truncation of the binary data is an error.
  for (std::size_t len = 0; len < b.size(); len += 13) {
    ASSERT_FALSE(ParseScan(b.substr(0, len), ScanFormat::kPcd, {}).ok()) << len;
  }
}

TEST(PcdTest, MalformedHeadersGiveReasons) {
  struct Case {
    std::string bytes;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {"VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\n", "DATA"},
      {"VERSION .7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n",
       "SIZE has 2"},
      {"VERSION .7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nDATA ascii\n1 2\n", "'z'"},
      {"VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 2\nPOINTS 5\nDATA "
       "ascii\n",
       "POINTS 5"},
      {"VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA lz4\n", "DATA kind"},
      {"VERSION .7\nFIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n", "TYPE"},
      {"VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nDATA ascii\n1 2 3\n4 5\n",
       "truncated"},
      {"VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 q\n",
       "not a number"},
      {"VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA binary_compressed\nab",
       "truncated"},
      {"VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 99999999999\nHEIGHT 1\n"
       "POINTS 99999999999\n"
       "DATA binary\n",
       "max_points"},
      {"VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWEIGHT 1\nDATA ascii\n",
       "unknown keyword"},
  };
  for (const Case& c : cases) {
    auto r = ParseScan(c.bytes, ScanFormat::kPcd, Few());
    ASSERT_FALSE(r.ok()) << c.bytes;
    EXPECT_NE(r.status().message().find(c.expect), std::string::npos)
        << r.status() << "\nexpected to mention: " << c.expect;
  }
}

TEST(PcdTest, CompressedWithLiteralOnlyLzfAndCorruption) {
  // An LZF stream of literal runs only (valid LZF, written here independently of the
  // decoder): 32-byte runs with control byte 31.
  const int n = 120;
  std::string raw;
  // Column-major: all x, then all y, then all z.
  for (int a = 0; a < 3; ++a) {
    for (int i = 0; i < n; ++i) Put<float>(&raw, static_cast<float>(a * 1000 + i), false);
  }
  std::string lzf;
  for (std::size_t p = 0; p < raw.size(); p += 32) {
    const std::size_t len = std::min<std::size_t>(32, raw.size() - p);
    lzf.push_back(static_cast<char>(len - 1));
    lzf += raw.substr(p, len);
  }
  std::string s = "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH " + std::to_string(n) +
                  "\nHEIGHT 1\nDATA binary_compressed\n";
  Put<std::uint32_t>(&s, static_cast<std::uint32_t>(lzf.size()), false);
  Put<std::uint32_t>(&s, static_cast<std::uint32_t>(raw.size()), false);
  s += lzf;
  auto c = ParseScan(s, ScanFormat::kPcd, {});
  ASSERT_TRUE(c.ok()) << c.status();
  ASSERT_EQ(c->size(), static_cast<std::size_t>(n));
  EXPECT_EQ(c->points[17], Eigen::Vector3f(17, 1017, 2017));
  // A back reference before the start of the output, a run past the end, a wrong size.
  std::string bad = s;
  const std::size_t data0 = s.size() - lzf.size();
  bad[data0] = static_cast<char>(0xE0);  // long back reference at offset 0
  EXPECT_FALSE(ParseScan(bad, ScanFormat::kPcd, {}).ok());
  EXPECT_FALSE(ParseScan(s.substr(0, s.size() - 5), ScanFormat::kPcd, {}).ok());
  std::string wrong = s;
  wrong[data0 - 4] = static_cast<char>(wrong[data0 - 4] + 4);
  EXPECT_FALSE(ParseScan(wrong, ScanFormat::kPcd, {}).ok());
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 2000; ++trial) {
    std::string t = s;
    t[rng() % t.size()] = static_cast<char>(rng() & 0xff);
    auto r = ParseScan(t, ScanFormat::kPcd, Few());
    if (r.ok()) {
      EXPECT_LE(r->size(), static_cast<std::size_t>(n));  // a flip may make a NaN
    }
  }
}

TEST(ParseScanTest, RandomGarbageAfterPlausibleHeadersNeverCrashes) {
  const std::vector<std::string> prefixes = {
      "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\n",
      "ply\nformat binary_big_endian 1.0\nelement vertex 5\nproperty list uchar float x\n",
      "ply\nformat binary_little_endian 1.0\nelement vertex 300\nproperty double x\n"
      "property double y\nproperty double z\nend_header\n",
      "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 300\nDATA binary\n",
      "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 300\nDATA binary_compressed\n",
      "VERSION .7\nFIELDS x y z\n",
      "1 2 3\n",
      ""};
  std::mt19937_64 rng(17);
  for (const std::string& prefix : prefixes) {
    for (int trial = 0; trial < 400; ++trial) {
      std::string s = prefix;
      const std::size_t n = rng() % 4000;
      for (std::size_t i = 0; i < n; ++i) {
        // Half printable text (so text parsers get far), half raw bytes.
        s.push_back(trial % 2 ? static_cast<char>(rng() & 0xff)
                              : " \n0123456789.-+eE,#nanif"[rng() % 24]);
      }
      for (ScanFormat f :
           {ScanFormat::kUnknown, ScanFormat::kPly, ScanFormat::kPcd, ScanFormat::kXyz}) {
        auto r = ParseScan(s, f, Few());
        if (r.ok()) {
          EXPECT_GT(r->size(), 0u);
        } else {
          EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << r.status();
        }
      }
    }
  }
}

TEST(ReadScanTest, FileErrorsNameTheFile) {
  TempDir dir;
  auto r = ReadScan(dir.File("missing.ply"));
  EXPECT_EQ(r.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(r.status().message().find("missing.ply"), std::string::npos);
  r = ReadScan(dir.File("scan.stl"));
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("format"), std::string::npos);
  fs::create_directories(dir.File("d.ply"));
  r = ReadScan(dir.File("d.ply"));
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  WriteBytes(dir.File("garbage.ply"), std::string("\x00\x01\x02garbage", 10));
  r = ReadScan(dir.File("garbage.ply"));
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("garbage.ply"), std::string::npos) << r.status();
  // The format argument overrides the extension.
  PointCloud c = RandomCloud(200, 8);
  ASSERT_TRUE(WriteXyz(dir.File("points.dat"), c).ok());
  auto x = ReadScan(dir.File("points.dat"), {}, nullptr, ScanFormat::kXyz);
  ASSERT_TRUE(x.ok()) << x.status();
  ExpectSameCloud(*x, c);
  // Writing into a missing directory is an error, not a crash.
  EXPECT_FALSE(WritePly(dir.File("no/such/dir/x.ply"), c).ok());
  EXPECT_FALSE(WriteXyz(dir.File("no/such/dir/x.xyz"), c).ok());
}

}  // namespace
}  // namespace calib::cloud
