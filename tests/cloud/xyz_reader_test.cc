// Tests of the XYZ text reader: tolerant syntax, bad lines named, max_points.
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace calib::cloud::test
