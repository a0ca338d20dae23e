// Tests of ValidateCloud and CloudFromPackedXyz: non-finite points dropped and counted,
// every limit with its reason, and each limit exactly at and one past its value.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "calib/cloud/scan_io.h"
#include "cloud_test_util.h"

namespace calib::cloud::test {
namespace {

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

TEST(ValidateCloudTest, LimitsAreInclusive) {
  ValidationOptions o;
  o.min_points = 100;
  o.max_points = 120;
  o.max_abs_coordinate_mm = 1000;  // RandomCloud stays within [-500, 900)
  auto check = [&](PointCloud c) { return ValidateCloud(c, o); };
  EXPECT_TRUE(check(RandomCloud(100, 1)).ok());
  EXPECT_TRUE(check(RandomCloud(120, 2)).ok());
  absl::Status s = check(RandomCloud(99, 3));
  EXPECT_NE(s.message().find("99 finite points"), std::string::npos) << s;
  s = check(RandomCloud(121, 4));
  EXPECT_NE(s.message().find("121 points, more than the 120 allowed"), std::string::npos) << s;
  // 100 points of which one is NaN: 99 finite.
  PointCloud nan = RandomCloud(100, 5);
  nan.points[40].z() = std::numeric_limits<float>::quiet_NaN();
  s = check(nan);
  EXPECT_NE(s.message().find("99 finite points (1 NaN/Inf dropped)"), std::string::npos) << s;
  // 121 points of which one is Inf: 120 finite, accepted.
  PointCloud inf = RandomCloud(121, 6);
  inf.points[0].x() = std::numeric_limits<float>::infinity();
  EXPECT_TRUE(check(inf).ok());
  // |coordinate| exactly at the limit is accepted; the next float above it is not.
  PointCloud edge = RandomCloud(110, 7);
  edge.points[5].x() = 1000.0f;
  edge.points[6].y() = -1000.0f;
  EXPECT_TRUE(check(edge).ok());
  edge.points[8].z() = std::nextafter(1000.0f, 2000.0f);
  s = check(edge);
  EXPECT_NE(s.message().find("point 8 has |coordinate|"), std::string::npos) << s;
}

TEST(CloudFromPackedXyzTest, CountIsCheckedBeforeCopying) {
  ValidationOptions o = Few();
  o.max_points = 150;
  std::vector<float> buf(3 * 151, 1.0f);
  EXPECT_TRUE(CloudFromPackedXyz(buf.data(), 150, o).ok());
  // 151 points are rejected even though one of them is NaN (150 would remain).
  buf[0] = std::numeric_limits<float>::quiet_NaN();
  auto r = CloudFromPackedXyz(buf.data(), 151, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("151 points"), std::string::npos) << r.status();
}

}  // namespace
}  // namespace calib::cloud::test
