// Our PCD reader against files written by PCL (ascii, binary, binary_compressed), with
// plain and extra-field point types.
#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "calib/cloud/scan_io.h"
#include "cloud_test_util.h"

namespace calib::cloud::test {
namespace {

template <typename PointT>
pcl::PointCloud<PointT> MakeCloud(std::size_t n, std::uint64_t seed, bool with_nan) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-400.f, 900.f);
  pcl::PointCloud<PointT> c;
  for (std::size_t i = 0; i < n; ++i) {
    PointT p;
    p.x = u(rng);
    p.y = u(rng);
    p.z = u(rng);
    if (with_nan && i % 17 == 5) p.y = std::numeric_limits<float>::quiet_NaN();
    c.push_back(p);
  }
  return c;
}

template <typename PointT>
void CheckAllEncodings(const pcl::PointCloud<PointT>& c) {
  const TempDir dir;
  std::vector<Eigen::Vector3f> finite;
  for (const auto& p : c.points) {
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) {
      finite.emplace_back(p.x, p.y, p.z);
    }
  }
  for (int mode = 0; mode < 3; ++mode) {
    const std::string path = dir.File("s" + std::to_string(mode) + ".pcd");
    int rc = 0;
    if (mode == 0) rc = pcl::io::savePCDFileASCII(path, c);
    if (mode == 1) rc = pcl::io::savePCDFileBinary(path, c);
    if (mode == 2) rc = pcl::io::savePCDFileBinaryCompressed(path, c);
    ASSERT_EQ(rc, 0);
    CloudReport r;
    auto got = ReadScan(path, {}, &r);
    ASSERT_TRUE(got.ok()) << got.status() << " mode " << mode;
    EXPECT_EQ(r.points_in, c.size());
    EXPECT_EQ(r.non_finite_dropped, c.size() - finite.size());
    ASSERT_EQ(got->size(), finite.size());
    for (std::size_t i = 0; i < finite.size(); ++i) {
      if (mode == 0) {
        // PCL's ascii writer prints a limited number of digits.
        ASSERT_LT((got->points[i] - finite[i]).cwiseAbs().maxCoeff(),
                  1e-6f * finite[i].cwiseAbs().maxCoeff() + 1e-6f)
            << "point " << i;
      } else {
        ASSERT_EQ(got->points[i], finite[i]) << "mode " << mode << " point " << i;
      }
    }
  }
}

TEST(PcdPclTest, PointXyzAllEncodings) {
  CheckAllEncodings(MakeCloud<pcl::PointXYZ>(20000, 1, false));
}

TEST(PcdPclTest, PointXyzrgbNormalWithNanAllEncodings) {
  CheckAllEncodings(MakeCloud<pcl::PointXYZRGBNormal>(5000, 2, true));
}

TEST(PcdPclTest, OrganizedCloudWithNan) {
  auto c = MakeCloud<pcl::PointXYZI>(640 * 3, 3, true);
  c.width = 640;
  c.height = 3;
  c.is_dense = false;
  CheckAllEncodings(c);
}

}  // namespace
}  // namespace calib::cloud::test
