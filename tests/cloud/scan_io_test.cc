// Tests of the scan_io entry points: format names and sniffing, ReadScan's file errors,
// and random garbage after plausible headers for every format (an error, never a crash).
#include "calib/cloud/scan_io.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "cloud_test_util.h"

namespace calib::cloud::test {
namespace {

namespace fs = std::filesystem;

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
}  // namespace calib::cloud::test
