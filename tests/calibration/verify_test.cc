// Verify (calib/calibration/verify.h): against closed forms and independent computations.
#include "calib/calibration/verify.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/presets.h"
#include "fixture.h"

namespace calib::calibration {
namespace {

using Eigen::Vector3d;

// A scanner-from-base transform of no particular kind.
Eigen::Isometry3d SomeScannerFrame() {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (Eigen::AngleAxisd(0.7, Vector3d(1, 2, 3).normalized()) *
                Eigen::AngleAxisd(-0.4, Vector3d::UnitX()))
                   .toRotationMatrix();
  t.translation() = Vector3d(-120.0, 35.5, 810.25);
  return t;
}

// The joint sets of the virtual cell's first `n` poses.
std::vector<std::vector<double>> CellJoints(int n) {
  const sim::VirtualCell cell = testing::PaperCell(3, 0.0, n);
  std::vector<std::vector<double>> q;
  for (const auto& p : cell.poses) q.push_back(p.joints_deg);
  return q;
}

// Observations where `arm`'s tool point, seen through `frame`, is measured exactly.
std::vector<Observation> ExactObservations(const kinematics::RobotModel& arm,
                                           const std::vector<std::vector<double>>& joints,
                                           const Eigen::Isometry3d& frame) {
  std::vector<Observation> obs;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    Observation o;
    o.pose_id = static_cast<std::int32_t>(i + 1);
    o.joints_deg = joints[i];
    o.apex_mm = frame * kinematics::ToolPoseUnchecked(arm, joints[i].data()).translation();
    obs.push_back(o);
  }
  return obs;
}

// Repeats of observation `base` (same joints) at apex + each offset, new pose ids from
// `first_id`.
void AddRepeats(const Observation& base, const std::vector<Vector3d>& offsets,
                std::int32_t first_id, std::vector<Observation>* obs) {
  for (std::size_t k = 0; k < offsets.size(); ++k) {
    Observation o = base;
    o.pose_id = first_id + static_cast<std::int32_t>(k);
    o.apex_mm = base.apex_mm + offsets[k];
    obs->push_back(o);
  }
}

// Independent rigid fit (Kabsch by SVD of the cross-covariance): dst ~ R src + t.
Eigen::Isometry3d KabschFit(const std::vector<Vector3d>& src, const std::vector<Vector3d>& dst) {
  Vector3d cs = Vector3d::Zero(), cd = Vector3d::Zero();
  for (std::size_t i = 0; i < src.size(); ++i) {
    cs += src[i];
    cd += dst[i];
  }
  cs /= static_cast<double>(src.size());
  cd /= static_cast<double>(src.size());
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < src.size(); ++i) h += (src[i] - cs) * (dst[i] - cd).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1 : 1;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = svd.matrixV() * d * svd.matrixU().transpose();
  t.translation() = cd - t.linear() * cs;
  return t;
}

TEST(Verify, ExactMeasurementsOfTheModelGiveZeroErrorsAndTheFrame) {
  const kinematics::RobotModel model = kinematics::Rb5_850();
  const Eigen::Isometry3d frame = SomeScannerFrame();
  const auto obs = ExactObservations(model, CellJoints(12), frame);
  auto r = Verify(model, obs);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->observation_count, 12);
  EXPECT_EQ(r->pose_count, 12);
  EXPECT_EQ(r->distance_errors.count, 12 * 11 / 2);
  EXPECT_LT(r->distance_errors.max_abs_mm, 1e-9);
  EXPECT_LT(r->position_errors.max_abs_mm, 1e-9);
  EXPECT_TRUE(r->scanner_from_base.isApprox(frame, 1e-9));
  EXPECT_TRUE(r->repeated_poses.empty());
  EXPECT_EQ(r->max_rp_mm, 0.0);
  EXPECT_TRUE(r->checks.empty());
  EXPECT_TRUE(r->passed);
}

// Repeats whose offsets sum to zero leave the barycentre on the exact point, so the fit is
// unchanged (AP = 0) and RP has a closed form.
TEST(Verify, RepeatabilityMatchesTheClosedForm) {
  const kinematics::RobotModel model = kinematics::Rb5_850();
  auto obs = ExactObservations(model, CellJoints(8), SomeScannerFrame());
  const double a = 0.03, b = 0.02, c = 0.05, d = 0.01;
  // Pose 3 measured 4 more times around its exact point (the first measurement moved to one
  // of them): distances a, a, 2b, 2b.
  const Observation p3 = obs[2];
  obs[2].apex_mm += Vector3d(a, 0, 0);
  AddRepeats(p3, {Vector3d(-a, 0, 0), Vector3d(0, 2 * b, 0), Vector3d(0, -2 * b, 0)}, 100, &obs);
  // Pose 6: 3 measurements, distances c, sqrt(c^2/4 + d^2) twice.
  const Observation p6 = obs[5];
  obs[5].apex_mm += Vector3d(0, 0, c);
  AddRepeats(p6, {Vector3d(d, 0, -c / 2), Vector3d(-d, 0, -c / 2)}, 200, &obs);

  auto r = Verify(model, obs);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->observation_count, 8 + 3 + 2);
  EXPECT_EQ(r->pose_count, 8);
  ASSERT_EQ(r->repeated_poses.size(), 2u);
  const RepeatedPose& g1 = r->repeated_poses[0];
  EXPECT_EQ(g1.pose_ids, (std::vector<std::int32_t>{3, 100, 101, 102}));
  EXPECT_EQ(g1.joints_deg, p3.joints_deg);
  EXPECT_NEAR((g1.barycentre_mm - p3.apex_mm).norm(), 0, 1e-9);
  const double mean1 = (a + 2 * b) / 2, std1 = std::abs(2 * b - a) / std::sqrt(3.0);
  EXPECT_NEAR(g1.mean_distance_mm, mean1, 1e-9);
  EXPECT_NEAR(g1.std_distance_mm, std1, 1e-9);
  EXPECT_NEAR(g1.rp_mm, mean1 + 3 * std1, 1e-9);
  EXPECT_NEAR(g1.ap_mm, 0, 1e-9);

  const RepeatedPose& g2 = r->repeated_poses[1];
  EXPECT_EQ(g2.pose_ids, (std::vector<std::int32_t>{6, 200, 201}));
  const double l2 = std::sqrt(c * c / 4 + d * d);
  const double mean2 = (c + 2 * l2) / 3;
  const double std2 = std::sqrt(((c - mean2) * (c - mean2) + 2 * (l2 - mean2) * (l2 - mean2)) / 2);
  EXPECT_NEAR(g2.mean_distance_mm, mean2, 1e-9);
  EXPECT_NEAR(g2.std_distance_mm, std2, 1e-9);
  EXPECT_NEAR(g2.rp_mm, mean2 + 3 * std2, 1e-9);
  EXPECT_NEAR(r->max_rp_mm, std::max(mean1 + 3 * std1, mean2 + 3 * std2), 1e-12);
  EXPECT_NEAR(r->max_ap_mm, 0, 1e-9);
  EXPECT_TRUE(r->scanner_from_base.isApprox(SomeScannerFrame(), 1e-9));
}

// A model with a known error (the nominal arm measured as the paper's Table 3 arm): the
// distance errors against a brute-force loop over the pairs of different poses, the fit and
// AP against an independent Kabsch fit, the position errors from it.
TEST(Verify, ModelErrorAgainstIndependentComputation) {
  const kinematics::RobotModel nominal = kinematics::Rb5_850();
  const kinematics::RobotModel truth = kinematics::Rb5_850Table3();
  auto obs = ExactObservations(truth, CellJoints(10), SomeScannerFrame());
  const Observation p1 = obs[0];
  AddRepeats(p1, {Vector3d(0.01, -0.02, 0.005), Vector3d(-0.015, 0.0, 0.02)}, 50, &obs);

  auto r = Verify(nominal, obs);
  ASSERT_TRUE(r.ok()) << r.status();

  auto tool = [&](const Observation& o) -> Vector3d {
    return kinematics::ToolPoseUnchecked(nominal, o.joints_deg.data()).translation();
  };
  double sum_sq = 0, max_e = 0;
  int count = 0;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    for (std::size_t j = i + 1; j < obs.size(); ++j) {
      if (obs[i].joints_deg == obs[j].joints_deg) continue;
      const double e =
          std::abs((tool(obs[i]) - tool(obs[j])).norm() - (obs[i].apex_mm - obs[j].apex_mm).norm());
      sum_sq += e * e;
      max_e = std::max(max_e, e);
      ++count;
    }
  }
  EXPECT_EQ(r->distance_errors.count, count);
  EXPECT_EQ(count, 12 * 11 / 2 - 3);  // minus the 3 pairs within the repeated pose
  EXPECT_NEAR(r->distance_errors.rms_mm, std::sqrt(sum_sq / count), 1e-9);
  EXPECT_NEAR(r->distance_errors.max_abs_mm, max_e, 1e-9);
  EXPECT_GT(r->distance_errors.rms_mm, 0.1);  // the nominal arm is ~1 mm off

  std::vector<Vector3d> src, dst;
  for (const auto& o : obs) {
    src.push_back(tool(o));
    dst.push_back(o.apex_mm);
  }
  const Eigen::Isometry3d fit = KabschFit(src, dst);
  EXPECT_TRUE(r->scanner_from_base.isApprox(fit, 1e-9));
  double pos_max = 0;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    pos_max = std::max(pos_max, (dst[i] - fit * src[i]).norm());
  }
  EXPECT_NEAR(r->position_errors.max_abs_mm, pos_max, 1e-9);

  ASSERT_EQ(r->repeated_poses.size(), 1u);
  const Vector3d bary = (obs[0].apex_mm + obs[10].apex_mm + obs[11].apex_mm) / 3;
  EXPECT_NEAR((r->repeated_poses[0].barycentre_mm - bary).norm(), 0, 1e-12);
  const double ap = (bary - fit * tool(p1)).norm();
  EXPECT_NEAR(r->repeated_poses[0].ap_mm, ap, 1e-9);
  EXPECT_GT(ap, 0.05);
  EXPECT_EQ(r->max_ap_mm, r->repeated_poses[0].ap_mm);
}

// The simulator's repeated poses measured with the true arm's model: the fit leaves only
// the apex noise (sigma per axis), so the distances to a barycentre of n measurements are
// sigma sqrt(1 - 1/n) chi_3 and RP ~ sigma sqrt(1 - 1/n) (E chi_3 + 3 sd chi_3), with
// E chi_3 = 2 sqrt(2 / pi), sd chi_3 = sqrt(3 - 8 / pi). AP is the barycentre's noise
// (sigma / sqrt(n) per axis: E = 2 sqrt(2 / pi) sigma / sqrt(n)).
TEST(Verify, SimulatedRepeatsOfTheTrueArmGiveTheNoiseRepeatability) {
  sim::CellOptions o;
  o.seed = 7;
  o.num_poses = 30;
  o.repeat_poses = 12;
  o.repeats = 10;
  const double sigma = 0.02;
  o.apex_noise_mm = sigma;
  auto cell = sim::SimulateCell(o);
  ASSERT_TRUE(cell.ok()) << cell.status();
  const auto obs = testing::ToObservations(*cell);
  auto r = Verify(cell->true_model, obs);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->pose_count, 30);
  ASSERT_EQ(r->repeated_poses.size(), 12u);
  const double n = 10;
  const double mean_chi = 2 * std::sqrt(2 / std::numbers::pi);
  const double sd_chi = std::sqrt(3 - 8 / std::numbers::pi);
  const double rp_expected = sigma * std::sqrt(1 - 1 / n) * (mean_chi + 3 * sd_chi);
  const double ap_expected = mean_chi * sigma / std::sqrt(n);
  double rp_mean = 0, ap_mean = 0;
  for (const RepeatedPose& p : r->repeated_poses) {
    EXPECT_EQ(p.pose_ids.size(), 10u);
    rp_mean += p.rp_mm / 12;
    ap_mean += p.ap_mm / 12;
  }
  EXPECT_NEAR(rp_mean, rp_expected, 0.15 * rp_expected);
  EXPECT_NEAR(ap_mean, ap_expected, 0.35 * ap_expected);
  // The nominal model on the same data: AP of the model error (~0.5 mm), RP unchanged.
  auto nominal = Verify(cell->nominal, obs);
  ASSERT_TRUE(nominal.ok());
  EXPECT_NEAR(nominal->max_rp_mm, r->max_rp_mm, 1e-12);
  EXPECT_GT(nominal->max_ap_mm, 10 * r->max_ap_mm);
  EXPECT_GT(nominal->distance_errors.rms_mm, 10 * r->distance_errors.rms_mm);
}

TEST(Verify, ThresholdsPassAtTheirValueAndFailJustBelow) {
  const kinematics::RobotModel nominal = kinematics::Rb5_850();
  auto obs = ExactObservations(kinematics::Rb5_850Table3(), CellJoints(10), SomeScannerFrame());
  AddRepeats(obs[4], {Vector3d(0.01, 0.0, 0.0), Vector3d(0.0, -0.03, 0.01)}, 40, &obs);
  auto plain = Verify(nominal, obs);
  ASSERT_TRUE(plain.ok()) << plain.status();

  VerifyOptions at;
  at.max_distance_error_rms_mm = plain->distance_errors.rms_mm;
  at.max_distance_error_mm = plain->distance_errors.max_abs_mm;
  at.max_rp_mm = plain->max_rp_mm;
  at.max_ap_mm = plain->max_ap_mm;
  auto r = Verify(nominal, obs, at);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->checks.size(), 4u);
  const char* names[] = {"distance_error_rms_mm", "distance_error_max_mm", "rp_mm", "ap_mm"};
  const double values[] = {at.max_distance_error_rms_mm, at.max_distance_error_mm, at.max_rp_mm,
                           at.max_ap_mm};
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(r->checks[k].name, names[k]);
    EXPECT_EQ(r->checks[k].value_mm, values[k]);
    EXPECT_EQ(r->checks[k].threshold_mm, values[k]);
    EXPECT_TRUE(r->checks[k].passed) << names[k];
  }
  EXPECT_TRUE(r->passed);

  // Each threshold alone just below its value fails it, and only it.
  for (int k = 0; k < 4; ++k) {
    VerifyOptions below;
    double* fields[] = {&below.max_distance_error_rms_mm, &below.max_distance_error_mm,
                        &below.max_rp_mm, &below.max_ap_mm};
    *fields[k] = std::nextafter(values[k], 0.0);
    auto b = Verify(nominal, obs, below);
    ASSERT_TRUE(b.ok()) << b.status();
    ASSERT_EQ(b->checks.size(), 1u);
    EXPECT_EQ(b->checks[0].name, names[k]);
    EXPECT_FALSE(b->checks[0].passed);
    EXPECT_FALSE(b->passed);
  }
}

TEST(Verify, SameCommandedPoseWithinTheTolerance) {
  const kinematics::RobotModel model = kinematics::Rb5_850();
  auto obs = ExactObservations(model, CellJoints(5), SomeScannerFrame());
  Observation near = obs[1];
  near.pose_id = 10;
  near.joints_deg[3] += 0.9e-3;
  obs.push_back(near);
  Observation far = obs[1];
  far.pose_id = 11;
  far.joints_deg[3] += 1.1e-3;
  obs.push_back(far);
  auto r = Verify(model, obs);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->pose_count, 6);
  ASSERT_EQ(r->repeated_poses.size(), 1u);
  EXPECT_EQ(r->repeated_poses[0].pose_ids, (std::vector<std::int32_t>{2, 10}));

  VerifyOptions wide;
  wide.same_pose_tolerance_deg = 0.01;
  auto w = Verify(model, obs, wide);
  ASSERT_TRUE(w.ok()) << w.status();
  EXPECT_EQ(w->pose_count, 5);
  EXPECT_EQ(w->repeated_poses[0].pose_ids, (std::vector<std::int32_t>{2, 10, 11}));
}

TEST(Verify, Errors) {
  const kinematics::RobotModel model = kinematics::Rb5_850();
  const auto good = ExactObservations(model, CellJoints(5), SomeScannerFrame());

  // Too few distinct poses, however many observations.
  std::vector<Observation> two = {good[0], good[1]};
  AddRepeats(good[0], {Vector3d(0.01, 0, 0), Vector3d(0, 0.01, 0)}, 20, &two);
  auto r = Verify(model, two);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("4 observations at 2 distinct commanded poses"),
            std::string::npos)
      << r.status();

  // RP / AP thresholds without a repeated pose.
  for (int k = 0; k < 2; ++k) {
    VerifyOptions o;
    (k == 0 ? o.max_rp_mm : o.max_ap_mm) = 0.1;
    r = Verify(model, good, o);
    EXPECT_EQ(r.status().code(), absl::StatusCode::kFailedPrecondition) << r.status();
  }
  VerifyOptions distance_only;
  distance_only.max_distance_error_mm = 0.1;
  EXPECT_TRUE(Verify(model, good, distance_only).ok());

  // Bad options name the field.
  for (double bad :
       {-0.1, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    VerifyOptions o;
    o.max_rp_mm = bad;
    r = Verify(model, good, o);
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(r.status().message().find("max_rp_mm"), std::string::npos) << r.status();
  }
  VerifyOptions tol;
  tol.same_pose_tolerance_deg = 2;
  r = Verify(model, good, tol);
  EXPECT_NE(r.status().message().find("same_pose_tolerance_deg"), std::string::npos);

  // Bad observations.
  auto dup = good;
  dup[3].pose_id = dup[1].pose_id;
  r = Verify(model, dup);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("pose 2 appears twice"), std::string::npos) << r.status();
  auto short_joints = good;
  short_joints[2].joints_deg.pop_back();
  r = Verify(model, short_joints);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("pose 3 has 5 joint values"), std::string::npos)
      << r.status();
  auto nan_apex = good;
  nan_apex[4].apex_mm.y() = std::numeric_limits<double>::quiet_NaN();
  r = Verify(model, nan_apex);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  auto negative = good;
  negative[0].pose_id = -1;
  EXPECT_EQ(Verify(model, negative).status().code(), absl::StatusCode::kInvalidArgument);

  // Too many observations (checked before any pair is visited).
  std::vector<Observation> many;
  for (int k = 0; k <= kMaxVerifyObservations; ++k) {
    Observation o = good[static_cast<std::size_t>(k) % good.size()];
    o.pose_id = k;
    many.push_back(o);
  }
  r = Verify(model, many);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kResourceExhausted) << r.status();
  many.pop_back();
  EXPECT_TRUE(Verify(model, many).ok());
}

}  // namespace
}  // namespace calib::calibration
