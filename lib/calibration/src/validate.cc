#include "validate.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/status_macros.h"
#include "calib/kinematics/forward_kinematics.h"
#include "problem.h"

namespace calib::calibration::internal {
namespace {

absl::Status CheckObservation(const kinematics::RobotModel& nominal, const Observation& o,
                              const CalibrationOptions& options) {
  const int n = nominal.num_joints();
  const std::string who = absl::StrCat("pose ", o.pose_id);
  if (static_cast<int>(o.joints_deg.size()) != n) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s has %d joint values, the model '%s' has %d joints", who,
                        o.joints_deg.size(), nominal.name, n));
  }
  for (int j = 0; j < n; ++j) {
    if (!std::isfinite(o.joints_deg[static_cast<size_t>(j)])) {
      return absl::InvalidArgumentError(absl::StrFormat("%s: joint q%d is not finite", who, j + 1));
    }
  }
  if (!o.apex_mm.allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat(who, ": apex_mm is not finite"));
  }
  if (options.check_joint_limits) {
    if (absl::Status s = kinematics::CheckJointLimits(nominal, o.joints_deg); !s.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat(who, ": ", s.message(), " (set check_joint_limits = false to allow)"));
    }
  }
  return absl::OkStatus();
}

absl::Status CheckSeparation(const std::vector<Observation>& observations, double min_deg) {
  for (size_t a = 0; a < observations.size(); ++a) {
    for (size_t b = a + 1; b < observations.size(); ++b) {
      if (observations[a].pose_id == observations[b].pose_id) continue;  // markers of a pose
      double dmax = 0;
      for (size_t j = 0; j < observations[a].joints_deg.size(); ++j) {
        dmax =
            std::max(dmax, std::abs(observations[a].joints_deg[j] - observations[b].joints_deg[j]));
      }
      if (dmax < min_deg) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "poses %d and %d are nearly the same (joints differ by at most %.3g deg < "
            "min_pose_separation_deg %.3g); remove one or use distinct poses",
            observations[a].pose_id, observations[b].pose_id, dmax, min_deg));
      }
    }
  }
  return absl::OkStatus();
}

// The pose model needs every pose's jig orientation, a rotation matrix.
absl::Status CheckOrientation(const Observation& o) {
  if (!o.orientation) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "pose %d has no jig orientation: the pose model needs one for every pose (captures "
        "from scans have it; a measured apex has none: use the position or distance model)",
        o.pose_id));
  }
  const Eigen::Matrix3d& r = *o.orientation;
  if (!r.allFinite() || (r.transpose() * r - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      r.determinant() < 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "pose %d: the jig orientation is not a rotation matrix (orthonormal, determinant +1)",
        o.pose_id));
  }
  return absl::OkStatus();
}

// The markers: each in [0, number of offsets]; one observation per (pose, marker); the
// observations of a pose share its joints; offsets at least 1 mm from the tool point.
absl::Status CheckMarkers(const kinematics::RobotModel& nominal,
                          const std::vector<Observation>& observations,
                          const CalibrationOptions& options) {
  const int extra = static_cast<int>(options.marker_offsets_mm.size());
  for (int m = 0; m < extra; ++m) {
    const auto& t = options.marker_offsets_mm[static_cast<size_t>(m)];
    if ((Eigen::Vector3d(t[0], t[1], t[2]) - nominal.tool_mm).norm() < 1.0) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "marker %d's offset is less than 1 mm from the model's tool point (marker 0): give "
          "each marker its own nominal offset",
          m + 1));
    }
  }
  std::map<std::int32_t, const Observation*> first;
  std::set<std::pair<std::int32_t, std::int32_t>> seen;
  for (const Observation& o : observations) {
    if (o.marker < 0 || o.marker > extra) {
      return absl::InvalidArgumentError(
          extra == 0 ? absl::StrFormat("pose %d has marker %d, but no marker offsets were given: "
                                       "give each marker's nominal offset on the flange in "
                                       "marker_offsets_mm (marker 0 is the tool point)",
                                       o.pose_id, o.marker)
                     : absl::StrFormat("pose %d: marker %d is not in [0, %d] (marker 0 is the "
                                       "tool point, 1..%d those of marker_offsets_mm)",
                                       o.pose_id, o.marker, extra, extra));
    }
    if (!seen.emplace(o.pose_id, o.marker).second) {
      return absl::InvalidArgumentError(
          extra == 0 ? absl::StrFormat("duplicate pose_id %d", o.pose_id)
                     : absl::StrFormat("duplicate pose_id %d marker %d", o.pose_id, o.marker));
    }
    auto [it, added] = first.emplace(o.pose_id, &o);
    if (!added && it->second->joints_deg != o.joints_deg) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "pose %d: markers %d and %d have different joints; the markers of one pose are "
          "measured at one set of joints",
          o.pose_id, it->second->marker, o.marker));
    }
  }
  return absl::OkStatus();
}

// Parameter names -> flags. `field` names the option in errors.
absl::Status Flags(const std::vector<std::string>& names, int num_links, int num_extra_markers,
                   const char* field, std::vector<bool>* flags) {
  flags->assign(static_cast<size_t>(kinematics::NumParameters(num_links) + 3 * num_extra_markers),
                false);
  for (const auto& name : names) {
    absl::StatusOr<int> idx = ModelColumnIndex(name, num_links, num_extra_markers);
    if (!idx.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(field, ": ", idx.status().message()));
    }
    (*flags)[static_cast<size_t>(*idx)] = true;
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ValidateInput(const kinematics::RobotModel& nominal,
                           const std::vector<Observation>& observations,
                           const CalibrationOptions& options) {
  RETURN_IF_ERROR(options.Validate());
  if (absl::Status s = nominal.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("nominal model: ", s.message()));
  }
  for (const Observation& o : observations) {
    if (o.pose_id < 0) {
      return absl::InvalidArgumentError(
          absl::StrFormat("pose_id %d is negative: pose ids are >= 0", o.pose_id));
    }
    RETURN_IF_ERROR(CheckObservation(nominal, o, options));
    if (options.model == MeasurementModel::kPose) RETURN_IF_ERROR(CheckOrientation(o));
  }
  RETURN_IF_ERROR(CheckMarkers(nominal, observations, options));
  if (options.min_pose_separation_deg > 0) {
    RETURN_IF_ERROR(CheckSeparation(observations, options.min_pose_separation_deg));
  }
  return absl::OkStatus();
}

absl::Status ParseParameterLists(const CalibrationOptions& options, int num_links,
                                 std::vector<bool>* pinned, std::vector<bool>* freed) {
  const int extra = static_cast<int>(options.marker_offsets_mm.size());
  RETURN_IF_ERROR(Flags(options.pinned_parameters, num_links, extra, "pinned_parameters", pinned));
  return Flags(options.freed_parameters, num_links, extra, "freed_parameters", freed);
}

absl::Status CheckResidualLimit(long long k, const CalibrationOptions& options) {
  const long long residuals = options.model == MeasurementModel::kPosition ? 3 * k
                              : options.model == MeasurementModel::kPose   ? 6 * k
                              : options.pairs == PairMode::kAllPairs       ? k * (k - 1) / 2
                                                                           : k - 1;
  if (residuals <= options.max_residuals) return absl::OkStatus();
  return absl::ResourceExhaustedError(
      absl::StrFormat("%d poses give %d residuals (%s), more than max_residuals %d; use "
                      "pairs = reference, fewer poses, or raise max_residuals",
                      k, residuals, PairModeName(options.pairs), options.max_residuals));
}

}  // namespace calib::calibration::internal
