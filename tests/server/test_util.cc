#include "test_util.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "calib/feature/jig.h"
#include "calib/sim/scanner.h"
#include "gtest/gtest.h"

namespace calib::server::testutil {

TestWithTempDir::TestWithTempDir() {
  static std::atomic<int> counter{0};
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string test =
      info != nullptr ? absl::StrCat(info->test_suite_name(), ".", info->name()) : "no-test";
  const std::filesystem::path p =
      std::filesystem::temp_directory_path() / absl::StrCat("calib_server_",
                                                            absl::StrReplaceAll(test, {{"/", "_"}}),
                                                            "_", ::getpid(), "_", counter++);
  std::error_code ec;
  std::filesystem::remove_all(p, ec);
  std::filesystem::create_directories(p, ec);
  EXPECT_FALSE(ec) << "cannot create " << p << ": " << ec.message();
  dir_ = p.string();
}

TestWithTempDir::~TestWithTempDir() {
  std::error_code ec;
  std::filesystem::remove_all(dir_, ec);
}

Scan JigScan(const Eigen::Vector3d& apex_mm, unsigned seed, bool with_jig) {
  feature::CubeCornerJig jig;
  jig.leg_length_mm = 50;
  sim::ScanOptions o;
  o.target_points = 20000;
  o.noise_sigma_mm = 0.02;
  o.seed = seed;
  if (!with_jig) o.hidden_faces_mask = 0b111;
  o.background_wall = !with_jig;
  o.background_z_mm = apex_mm.z() + 100;
  o.background_half_size_mm = 60;
  const feature::JigPose pose = sim::FacingPose(apex_mm, 10, 20, seed);
  absl::StatusOr<sim::RenderedScan> r = sim::RenderScan(jig, {pose}, o);
  EXPECT_TRUE(r.ok()) << r.status();
  Scan s;
  if (!r.ok()) return s;
  s.points = static_cast<int64_t>(r->cloud.size());
  s.bytes.assign(reinterpret_cast<const char*>(r->cloud.points.data()),
                 static_cast<size_t>(s.points) * 12);
  s.true_apex_mm = pose.apex_mm;
  return s;
}

}  // namespace calib::server::testutil
