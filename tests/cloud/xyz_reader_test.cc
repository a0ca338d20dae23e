// Tests of the XYZ text reader: tolerant syntax, bad lines named, max_points.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "calib/cloud/scan_io.h"
#include "cloud_test_util.h"

namespace calib::cloud::test {
namespace {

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

TEST(XyzTest, MaxPointsCountsPointLinesOnly) {
  ValidationOptions o = Few();
  o.max_points = 150;
  std::string s = "# header\n";
  for (int i = 0; i < 150; ++i) s += std::to_string(i) + " 1 2\n# comment\n\n";
  auto at = ParseScan(s, ScanFormat::kXyz, o);
  ASSERT_TRUE(at.ok()) << at.status();
  EXPECT_EQ(at->size(), 150u);
  EXPECT_EQ(at->points[149], Eigen::Vector3f(149, 1, 2));
  // A NaN line is a point too: the limit is on the lines read, before validation.
  auto over = ParseScan(s + "nan 0 0\n", ScanFormat::kXyz, o);
  ASSERT_FALSE(over.ok());
  EXPECT_NE(over.status().message().find("more than max_points = 150"), std::string::npos)
      << over.status();
}

// Numbers beyond double's range: too small reads as (signed) zero, as strtod would, too
// large as infinity (dropped as non-finite). The expected values are worked out by hand.
TEST(XyzTest, NumbersOutOfDoubleRange) {
  const std::string zeros(400, '0');
  const std::string s = "1e-400 -1E-400 2.5e-9999999999999999999999\n" +  // 0, -0, 0
                        ("0." + zeros + "1e300 1e1 -1e-5000\n") +         // 1e-101, 10, -0
                        ("1" + zeros + "e-800 2 3\n") +                   // 1e-400, 2, 3
                        "1e400 1 1\n" +                                   // inf: dropped
                        ("1 -1" + zeros + " 1\n") +                       // -1e400: dropped
                        ("1" + zeros + "e-10 1 1\n");                     // 1e390: dropped
  CloudReport r;
  auto c = ParseScan(s, ScanFormat::kXyz, Few(), &r);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(r.points_in, 6u);
  EXPECT_EQ(r.non_finite_dropped, 3u);
  ASSERT_EQ(c->size(), 3u);
  EXPECT_EQ(c->points[0], Eigen::Vector3f(0, 0, 0));
  EXPECT_TRUE(std::signbit(c->points[0].y()));
  EXPECT_FALSE(std::signbit(c->points[0].x()));
  EXPECT_EQ(c->points[1], Eigen::Vector3f(0, 10, 0));  // 1e-101 is 0 as a float
  EXPECT_TRUE(std::signbit(c->points[1].z()));
  EXPECT_EQ(c->points[2], Eigen::Vector3f(0, 2, 3));
}

}  // namespace
}  // namespace calib::cloud::test
