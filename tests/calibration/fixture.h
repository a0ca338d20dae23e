// Shared helpers for the calibration tests: the simulated paper cell.
#ifndef CALIB_TESTS_CALIBRATION_FIXTURE_H_
#define CALIB_TESTS_CALIBRATION_FIXTURE_H_

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "calib/base/random.h"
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
inline std::vector<Observation> Subset(const std::vector<Observation>& obs, std::int32_t reference,
                                       const std::vector<std::int32_t>& ids) {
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

// Monte Carlo of the standard errors: `draws` calibrations of the poses of `clean` (a
// noise-free cell) with isotropic Gaussian apex noise of `sigma_mm` per axis (seeded). For
// each parameter, the empirical standard deviation of its value over the draws divided by
// its mean reported std_error (NaN for parameters without a standard error: fixed ones).
inline std::vector<double> SpreadOverStdError(const sim::VirtualCell& clean,
                                              const CalibrationOptions& options, double sigma_mm,
                                              int draws, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, sigma_mm);
  std::vector<std::vector<double>> values;
  std::vector<double> reported;
  for (int d = 0; d < draws; ++d) {
    auto obs = ToObservations(clean);
    for (auto& ob : obs) ob.apex_mm += base::DrawVector3(g, rng);
    auto r = Calibrate(clean.nominal, obs, options);
    EXPECT_TRUE(r.ok()) << r.status();
    if (!r.ok()) return {};
    values.resize(r->parameters.size());
    reported.resize(r->parameters.size(), 0.0);
    for (size_t i = 0; i < r->parameters.size(); ++i) {
      values[i].push_back(r->parameters[i].value);
      reported[i] += r->parameters[i].std_error / draws;
    }
  }
  std::vector<double> ratio(values.size(), std::nan(""));
  for (size_t i = 0; i < values.size(); ++i) {
    if (reported[i] == 0) continue;
    double mean = 0, var = 0;
    for (double v : values[i]) mean += v / draws;
    for (double v : values[i]) var += (v - mean) * (v - mean) / (draws - 1);
    ratio[i] = std::sqrt(var) / reported[i];
  }
  return ratio;
}

}  // namespace calib::calibration::testing

#endif  // CALIB_TESTS_CALIBRATION_FIXTURE_H_
