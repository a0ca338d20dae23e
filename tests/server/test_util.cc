#include "test_util.h"

#include "calib/feature/jig.h"
#include "calib/sim/scanner.h"
#include "gtest/gtest.h"

namespace calib::server::testutil {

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
