#include "calib/calibration/verify.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <set>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/kinematics/forward_kinematics.h"
#include "error_accumulator.h"

namespace calib::calibration {
namespace {

using internal::ErrorAccumulator;

bool SameCommandedPose(const std::vector<double>& a, const std::vector<double>& b,
                       double tolerance_deg) {
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (std::abs(a[k] - b[k]) > tolerance_deg) return false;
  }
  return true;
}

absl::Status CheckVerifyObservations(const kinematics::RobotModel& model,
                                     const std::vector<Observation>& observations) {
  if (absl::Status s = model.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("model: ", s.message()));
  }
  const std::size_t n = static_cast<std::size_t>(model.num_joints());
  std::set<std::int32_t> ids;
  for (std::size_t i = 0; i < observations.size(); ++i) {
    const Observation& o = observations[i];
    if (o.pose_id < 0) {
      return absl::InvalidArgumentError(
          absl::StrFormat("observation %d: pose id %d is negative", i + 1, o.pose_id));
    }
    if (!ids.insert(o.pose_id).second) {
      return absl::InvalidArgumentError(absl::StrFormat("pose %d appears twice", o.pose_id));
    }
    if (o.joints_deg.size() != n) {
      return absl::InvalidArgumentError(
          absl::StrFormat("pose %d has %d joint values, the model '%s' has %d joints", o.pose_id,
                          o.joints_deg.size(), model.name, n));
    }
    for (std::size_t k = 0; k < n; ++k) {
      if (!std::isfinite(o.joints_deg[k])) {
        return absl::InvalidArgumentError(
            absl::StrFormat("pose %d: joint q%d is not finite", o.pose_id, k + 1));
      }
    }
    if (!o.apex_mm.allFinite()) {
      return absl::InvalidArgumentError(
          absl::StrFormat("pose %d: the apex is not finite", o.pose_id));
    }
  }
  return absl::OkStatus();
}

void AddCheck(const char* name, double threshold, double value, VerificationReport* r) {
  if (threshold <= 0) return;
  ThresholdCheck& c = r->checks.emplace_back();
  c.name = name;
  c.threshold_mm = threshold;
  c.value_mm = value;
  c.passed = value <= threshold;
  r->passed = r->passed && c.passed;
}

}  // namespace

absl::Status VerifyOptions::Validate() const {
  for (auto [name, v] : {std::pair{"max_distance_error_rms_mm", max_distance_error_rms_mm},
                         std::pair{"max_distance_error_mm", max_distance_error_mm},
                         std::pair{"max_rp_mm", max_rp_mm}, std::pair{"max_ap_mm", max_ap_mm}}) {
    if (!std::isfinite(v) || v < 0) {
      return absl::InvalidArgumentError(
          absl::StrFormat("%s must be a finite value >= 0 (0: not checked), got %g", name, v));
    }
  }
  if (!std::isfinite(same_pose_tolerance_deg) || same_pose_tolerance_deg < 0 ||
      same_pose_tolerance_deg > 1) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "same_pose_tolerance_deg must be in [0, 1], got %g", same_pose_tolerance_deg));
  }
  return absl::OkStatus();
}

absl::StatusOr<VerificationReport> Verify(const kinematics::RobotModel& model,
                                          const std::vector<Observation>& observations,
                                          const VerifyOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (observations.size() > static_cast<std::size_t>(kMaxVerifyObservations)) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "%d observations: verification takes at most %d (it visits every pair); verify the "
        "poses in several sessions",
        observations.size(), kMaxVerifyObservations));
  }
  if (absl::Status s = CheckVerifyObservations(model, observations); !s.ok()) return s;

  // 1. Commanded poses.
  std::vector<std::vector<std::size_t>> groups;
  std::vector<int> group_of(observations.size());
  for (std::size_t i = 0; i < observations.size(); ++i) {
    std::size_t g = 0;
    while (g < groups.size() &&
           !SameCommandedPose(observations[groups[g][0]].joints_deg, observations[i].joints_deg,
                              options.same_pose_tolerance_deg)) {
      ++g;
    }
    if (g == groups.size()) groups.emplace_back();
    groups[g].push_back(i);
    group_of[i] = static_cast<int>(g);
  }
  if (groups.size() < static_cast<std::size_t>(kMinVerifyPoses)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "too few poses: %d observations at %d distinct commanded poses; verification needs at "
        "least %d distinct poses",
        observations.size(), groups.size(), kMinVerifyPoses));
  }
  bool any_repeat = false;
  for (const auto& g : groups) any_repeat = any_repeat || g.size() >= 2;
  if (!any_repeat && (options.max_rp_mm > 0 || options.max_ap_mm > 0)) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "max_rp_mm / max_ap_mm need repeated poses (the same joints measured at least twice, "
        "within %g deg), but all %d observations are at distinct poses",
        options.same_pose_tolerance_deg, observations.size()));
  }

  // The model's tool points (base frame) and the measured apexes (scanner frame).
  const std::size_t m = observations.size();
  Eigen::Matrix3Xd predicted(3, m), measured(3, m);
  for (std::size_t i = 0; i < m; ++i) {
    predicted.col(static_cast<Eigen::Index>(i)) =
        kinematics::ToolPoseUnchecked(model, observations[i].joints_deg.data()).translation();
    measured.col(static_cast<Eigen::Index>(i)) = observations[i].apex_mm;
  }
  {
    const Eigen::Matrix3Xd centred = predicted.colwise() - predicted.rowwise().mean();
    const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::Matrix3Xd>(centred).singularValues();
    if (!(sv(1) > 1e-9 * std::max(sv(0), 1.0))) {
      return absl::InvalidArgumentError(
          "the model's tool points of all poses lie on one line: the rigid fit onto the "
          "measured apexes is not unique (use poses spread in the field)");
    }
  }

  VerificationReport r;
  r.observation_count = static_cast<int>(m);
  r.pose_count = static_cast<int>(groups.size());

  // 2. Distance errors.
  ErrorAccumulator distances;
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = i + 1; j < m; ++j) {
      if (group_of[i] == group_of[j]) continue;
      const auto ii = static_cast<Eigen::Index>(i), jj = static_cast<Eigen::Index>(j);
      distances.Add((predicted.col(ii) - predicted.col(jj)).norm() -
                    (measured.col(ii) - measured.col(jj)).norm());
    }
  }
  r.distance_errors = distances.Stats();

  // 3. The rigid fit and the position errors.
  r.scanner_from_base.matrix() = Eigen::umeyama(predicted, measured, /*with_scaling=*/false);
  ErrorAccumulator positions;
  for (std::size_t i = 0; i < m; ++i) {
    const auto ii = static_cast<Eigen::Index>(i);
    positions.Add((measured.col(ii) - r.scanner_from_base * predicted.col(ii)).norm());
  }
  r.position_errors = positions.Stats();

  // 4. Repeatability and accuracy per repeated pose.
  for (const auto& g : groups) {
    if (g.size() < 2) continue;
    RepeatedPose& p = r.repeated_poses.emplace_back();
    p.joints_deg = observations[g[0]].joints_deg;
    for (std::size_t i : g) {
      p.pose_ids.push_back(observations[i].pose_id);
      p.barycentre_mm += observations[i].apex_mm;
    }
    const double n = static_cast<double>(g.size());
    p.barycentre_mm /= n;
    std::vector<double> l;
    for (std::size_t i : g) l.push_back((observations[i].apex_mm - p.barycentre_mm).norm());
    double sum = 0;
    for (double v : l) sum += v;
    p.mean_distance_mm = sum / n;
    double ss = 0;
    for (double v : l) ss += (v - p.mean_distance_mm) * (v - p.mean_distance_mm);
    p.std_distance_mm = std::sqrt(ss / (n - 1));
    p.rp_mm = p.mean_distance_mm + 3 * p.std_distance_mm;
    p.commanded_mm = r.scanner_from_base * predicted.col(static_cast<Eigen::Index>(g[0]));
    p.ap_mm = (p.barycentre_mm - p.commanded_mm).norm();
    r.max_rp_mm = std::max(r.max_rp_mm, p.rp_mm);
    r.max_ap_mm = std::max(r.max_ap_mm, p.ap_mm);
  }

  // 5. Thresholds.
  AddCheck("distance_error_rms_mm", options.max_distance_error_rms_mm, r.distance_errors.rms_mm,
           &r);
  AddCheck("distance_error_max_mm", options.max_distance_error_mm, r.distance_errors.max_abs_mm,
           &r);
  AddCheck("rp_mm", options.max_rp_mm, r.max_rp_mm, &r);
  AddCheck("ap_mm", options.max_ap_mm, r.max_ap_mm, &r);
  return r;
}

}  // namespace calib::calibration
