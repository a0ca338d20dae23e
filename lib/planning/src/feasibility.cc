#include "calib/planning/feasibility.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"
#include "calib/base/rotation.h"
#include "calib/base/status_macros.h"
#include "calib/base/units.h"
#include "calib/kinematics/forward_kinematics.h"

namespace calib::planning {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;

absl::StatusOr<Isometry3d> ScannerFromBase(const ScannerGeometry& scanner) {
  const Vector3d axis = scanner.look_at_mm - scanner.position_mm;
  if (!axis.allFinite() || axis.norm() < 1e-9) {
    return absl::InvalidArgumentError("scanner look_at_mm must differ from position_mm");
  }
  return base::LookAlongFrame(scanner.position_mm, axis).inverse();
}

bool InMeasurementVolume(const ScannerGeometry& scanner, const Vector3d& apex_scanner_mm) {
  const double z = apex_scanner_mm.z();
  const double wd = scanner.working_distance_mm;
  if (!(std::abs(z - wd) <= 0.5 * scanner.depth_mm)) return false;
  const double scale = z / wd;  // the pyramid widens with depth
  return std::abs(apex_scanner_mm.x()) <= 0.5 * scanner.fov_width_mm * scale &&
         std::abs(apex_scanner_mm.y()) <= 0.5 * scanner.fov_height_mm * scale;
}

std::array<double, 3> FaceIncidencesDeg(const Matrix3d& jig_rotation, const Vector3d& apex_mm,
                                        const Vector3d& scanner_mm) {
  const Vector3d to_scanner = (scanner_mm - apex_mm).normalized();
  std::array<double, 3> out{};
  for (int j = 0; j < 3; ++j) {
    const double c = std::clamp(-jig_rotation.col(j).dot(to_scanner), -1.0, 1.0);
    out[static_cast<size_t>(j)] = RadToDeg(std::acos(c));
  }
  return out;
}

double SegmentDistance(const Vector3d& p0, const Vector3d& p1, const Vector3d& q0,
                       const Vector3d& q1) {
  // Closest points of two segments (Ericson, Real-Time Collision Detection, 5.1.9).
  const Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  constexpr double kEps = 1e-12;
  double s = 0, t = 0;
  if (a <= kEps && e <= kEps) return r.norm();
  if (a <= kEps) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kEps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2);
      const double denom = a * e - b * b;
      s = denom > kEps * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p0 + s * d1) - (q0 + t * d2)).norm();
}

std::pair<int, int> SelfCollision(const std::vector<Vector3d>& points_mm, double radius_mm) {
  const int ns = static_cast<int>(points_mm.size()) - 1;
  std::vector<double> length(static_cast<size_t>(std::max(ns, 0)));
  for (int i = 0; i < ns; ++i) {
    length[static_cast<size_t>(i)] =
        (points_mm[static_cast<size_t>(i) + 1] - points_mm[static_cast<size_t>(i)]).norm();
  }
  for (int i = 0; i < ns; ++i) {
    double between = 0;  // chain length strictly between segments i and j
    for (int j = i + 2; j < ns; ++j) {
      between += length[static_cast<size_t>(j) - 1];
      // Capsules closer along the chain than their diameter always touch at the joint
      // between them: they are neighbours, not a collision.
      if (between < 2 * radius_mm) continue;
      const double d =
          SegmentDistance(points_mm[static_cast<size_t>(i)], points_mm[static_cast<size_t>(i) + 1],
                          points_mm[static_cast<size_t>(j)], points_mm[static_cast<size_t>(j) + 1]);
      if (d < 2 * radius_mm) return {i, j};
    }
  }
  return {-1, -1};
}

double JointDistanceDeg(absl::Span<const double> a, absl::Span<const double> b) {
  double m = 0;
  for (size_t k = 0; k < a.size() && k < b.size(); ++k) m = std::max(m, std::abs(a[k] - b[k]));
  return m;
}

absl::StatusOr<Feasibility> CheckFeasibility(const kinematics::RobotModel& model,
                                             const PlanOptions& options,
                                             const Matrix3d& flange_to_jig,
                                             absl::Span<const double> joints_deg) {
  ASSIGN_OR_RETURN(const std::vector<Isometry3d> frames, kinematics::LinkFrames(model, joints_deg));
  ASSIGN_OR_RETURN(const Isometry3d scanner_from_base, ScannerFromBase(options.scanner));
  Feasibility out;
  const Isometry3d& flange = frames.back();
  out.apex_mm = flange * model.tool_mm;
  const Matrix3d jig_rotation = flange.linear() * flange_to_jig;
  out.incidence_deg = FaceIncidencesDeg(jig_rotation, out.apex_mm, options.scanner.position_mm);
  if (!kinematics::CheckJointLimits(model, joints_deg).ok()) {
    out.failed = Infeasibility::kJointLimits;
    out.reason = "joint limits";
    return out;
  }
  bool inside = InMeasurementVolume(options.scanner, scanner_from_base * out.apex_mm);
  for (int j = 0; j < 3 && inside; ++j) {  // the jig's other corners: the faces must be seen
    inside = InMeasurementVolume(
        options.scanner,
        scanner_from_base * (out.apex_mm + options.jig_leg_length_mm * jig_rotation.col(j)));
  }
  if (!inside) {
    out.failed = Infeasibility::kOutsideVolume;
    out.reason = "outside the measurement volume";
    return out;
  }
  const double worst = *std::max_element(out.incidence_deg.begin(), out.incidence_deg.end());
  if (worst >= options.max_incidence_deg) {
    out.failed = Infeasibility::kIncidence;
    out.reason = absl::StrFormat("a jig face is seen at %.1f deg >= max_incidence_deg %.1f", worst,
                                 options.max_incidence_deg);
    return out;
  }
  std::vector<Vector3d> points;
  points.reserve(frames.size() + 1);
  for (const Isometry3d& f : frames) {
    if (points.empty() || (f.translation() - points.back()).norm() > 1e-6) {
      points.push_back(f.translation());
    }
  }
  if ((out.apex_mm - points.back()).norm() > 1e-6) points.push_back(out.apex_mm);
  const auto [i, j] = SelfCollision(points, options.link_radius_mm);
  if (i >= 0) {
    out.failed = Infeasibility::kSelfCollision;
    out.reason = absl::StrFormat("self-collision of link segments %d and %d", i, j);
    return out;
  }
  out.feasible = true;
  return out;
}

}  // namespace calib::planning
