// Shared helpers for the calibration tests: the simulated paper cell.
#ifndef CALIB_TESTS_CALIBRATION_FIXTURE_H_
#define CALIB_TESTS_CALIBRATION_FIXTURE_H_

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "calib/calibration/calibrate.h"
#include "calib/kinematics/presets.h"
#include "calib/sim/cell.h"

namespace calib::calibration::testing {

inline sim::VirtualCell PaperCell(std::uint64_t seed, double apex_noise_mm, int num_poses = 64) {
  sim::CellOptions o;
  o.seed = seed;
  o.apex_noise_mm = apex_noise_mm;
  o.num_poses = num_poses;
  auto cell = sim::SimulateCell(o);
  EXPECT_TRUE(cell.ok()) << cell.status();
  return *cell;
}

inline std::vector<Observation> ToObservations(const sim::VirtualCell& cell) {
  std::vector<Observation> obs;
  for (const auto& p : cell.poses) {
    Observation o;
    o.pose_id = p.pose_id;
    o.joints_deg = p.joints_deg;
    o.apex_mm = p.measured_apex_mm;
    o.orientation = p.true_jig_pose.rotation;
    obs.push_back(o);
  }
  return obs;
}

// The paper's options: 50 training poses (49 distances) / 13 held out of 64... here 64 poses
// = 1 reference + 50 training + 13 test (test_fraction 13/63).
inline CalibrationOptions PaperSplit(CalibrationOptions o = {}) {
  o.split.test_fraction = 13.0 / 63.0;
  return o;
}

// The true arm (paper Table 3) in the identifiable parametrisation chosen by the analysis:
// d6 and tool_z translate along the same axis, so only their sum is identifiable; the
// analysis keeps d6 and fixes tool_z at nominal, so the equivalent true d6 is
// d6_true + (tool_z_true - tool_z_nominal). Every other parameter the analysis fixes is at
// its nominal value in Table 3.
inline kinematics::RobotModel EquivalentTruth() {
  kinematics::RobotModel t = kinematics::Rb5_850Table3();
  const kinematics::RobotModel nom = kinematics::Rb5_850();
  t.links[5].d_mm += t.tool_mm.z() - nom.tool_mm.z();
  t.tool_mm = nom.tool_mm;
  return t;
}

// Observations of the poses with the given ids (reference first).
inline std::vector<Observation> Subset(const std::vector<Observation>& obs,
                                       const std::string& reference,
                                       const std::vector<std::string>& ids) {
  std::vector<Observation> out;
  for (const auto& o : obs) {
    if (o.pose_id == reference) out.push_back(o);
  }
  for (const auto& id : ids) {
    for (const auto& o : obs) {
      if (o.pose_id == id) out.push_back(o);
    }
  }
  return out;
}

}  // namespace calib::calibration::testing

#endif  // CALIB_TESTS_CALIBRATION_FIXTURE_H_
