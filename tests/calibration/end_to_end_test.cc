// Scans -> apex estimation (calib::feature) -> calibration, on the virtual cell.
#include <gtest/gtest.h>

#include "calib/calibration/calibrate.h"
#include "calib/feature/apex.h"
#include "calib/sim/cell.h"
#include "fixture.h"

namespace calib::calibration {
namespace {

TEST(EndToEnd, RenderedScansToCalibratedArm) {
  sim::CellOptions co;
  co.seed = 17;
  co.apex_noise_mm = 0.0;  // the measurement is the feature estimate below
  co.render_scans = true;
  co.scan.target_points = 10000;
  co.scan.noise_sigma_mm = 0.02;
  co.scan.outlier_fraction = 0.02;
  auto cell = sim::SimulateCell(co);
  ASSERT_TRUE(cell.ok()) << cell.status();
  std::vector<Observation> obs;
  double worst_apex_error = 0;
  for (const auto& p : cell->poses) {
    feature::ApexOptions fo;
    fo.jig = co.jig;
    auto apex = feature::EstimateApex(p.scan->cloud, fo);
    ASSERT_TRUE(apex.ok()) << p.pose_id << ": " << apex.status();
    worst_apex_error = std::max(worst_apex_error, (apex->apex_mm - p.true_apex_mm).norm());
    obs.push_back({p.pose_id, p.joints_deg, apex->apex_mm, apex->rotation});
  }
  EXPECT_LT(worst_apex_error, 0.05);
  auto r = Calibrate(cell->nominal, obs, testing::PaperSplit());
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->converged);
  auto true_test = EvaluateDistanceErrors(
      cell->true_model,
      testing::Subset(obs, r->diagnostics.reference_pose_id, r->diagnostics.test_pose_ids));
  ASSERT_TRUE(true_test.ok());
  EXPECT_LT(r->stats.test_after.rms_mm, 0.05);
  EXPECT_LT(r->stats.test_after.rms_mm, 1.5 * true_test->rms_mm + 0.002);
  EXPECT_LT(r->stats.test_after.rms_mm, 0.1 * r->stats.test_before.rms_mm);
}

}  // namespace
}  // namespace calib::calibration
