// Tests of the writers: exact round trips and the binary layout.
#include <gtest/gtest.h>

#include <string>

#include "calib/cloud/scan_io.h"
#include "cloud_test_util.h"

namespace calib::cloud::test {
namespace {

TEST(ScanWriterTest, PlyBinaryAndAsciiRoundTripsAreExact) {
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

}  // namespace
}  // namespace calib::cloud::test
