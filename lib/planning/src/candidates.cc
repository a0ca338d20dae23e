#include "candidates.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "calib/base/random.h"
#include "calib/base/status_macros.h"
#include "calib/base/units.h"
#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/tool_pose_ik.h"
#include "calib/planning/feasibility.h"

namespace calib::planning::internal {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

// The jig's symmetry axis (apex -> base) in the jig frame (feature/jig.h).
const Vector3d kJigAxis = Vector3d::Ones().normalized();

}  // namespace

bool SolveCandidateIk(const kinematics::RobotModel& model, const Isometry3d& target,
                      std::vector<double>* q) {
  kinematics::ToolPoseIkOptions options;
  options.max_iterations = 100;
  options.position_tolerance_mm = 1e-6;
  options.rotation_tolerance_rad = 1e-9;
  if (kinematics::SolveToolPoseIk(model, target, q, options)) return true;
  // Not converged that tightly within 100 steps: close enough is good enough for a candidate.
  const auto t = kinematics::ToolPose(model, *q);
  if (!t.ok()) return false;
  const Eigen::AngleAxisd aa(target.linear() * t->linear().transpose());
  return (target.translation() - t->translation()).norm() < 1e-4 && std::abs(aa.angle()) < 1e-7;
}

void WrapJoints(const kinematics::RobotModel& model, std::vector<double>* q) {
  for (size_t k = 0; k < q->size() && k < model.links.size(); ++k) {
    const kinematics::Link& l = model.links[k];
    double v = std::remainder((*q)[k], 360.0);  // in [-180, 180]
    while (v < l.joint_min_deg && v + 360.0 <= l.joint_max_deg) v += 360.0;
    while (v > l.joint_max_deg && v - 360.0 >= l.joint_min_deg) v -= 360.0;
    (*q)[k] = v;
  }
}

absl::StatusOr<CandidatePool> GenerateCandidates(const kinematics::RobotModel& model,
                                                 const PlanOptions& options,
                                                 const Matrix3d& flange_to_jig) {
  ASSIGN_OR_RETURN(const Isometry3d scanner_from_base, ScannerFromBase(options.scanner));
  const Isometry3d base_from_scanner = scanner_from_base.inverse();
  const ScannerGeometry& s = options.scanner;
  // With a tilt t off the viewing ray, no face is seen at more than 54.74 + t deg.
  const double face_angle_deg = RadToDeg(std::acos(1.0 / std::sqrt(3.0)));
  const double max_tilt_deg = options.max_tilt_deg > 0
                                  ? options.max_tilt_deg
                                  : std::max(0.0, options.max_incidence_deg - face_angle_deg);
  const int n = model.num_joints();
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  CandidatePool pool;
  for (int t = 0; t < options.num_candidates; ++t) {
    // Apex target uniform in the measurement volume (scanner frame).
    const Vector3d u = base::DrawVector3(uni, rng);
    const double z = s.working_distance_mm + s.depth_mm * (u.z() - 0.5);
    const double scale = z / s.working_distance_mm;
    const Vector3d apex_s(s.fov_width_mm * (u.x() - 0.5) * scale,
                          s.fov_height_mm * (u.y() - 0.5) * scale, z);
    const double spin = 2 * std::numbers::pi * uni(rng);
    const double tilt = DegToRad(max_tilt_deg) * std::sqrt(uni(rng));
    const double psi = 2 * std::numbers::pi * uni(rng);
    std::vector<double> q(static_cast<size_t>(n));
    for (int k = 0; k < n; ++k) {
      const kinematics::Link& l = model.links[static_cast<size_t>(k)];
      const double lo = std::max(l.joint_min_deg, -180.0);
      const double hi = std::min(l.joint_max_deg, 180.0);
      q[static_cast<size_t>(k)] = lo + (hi - lo) * uni(rng);
    }
    // Jig rotation: symmetry axis along the viewing ray (away from the scanner), spun
    // about it, tilted about a perpendicular axis.
    const Vector3d apex_b = base_from_scanner * apex_s;
    const Vector3d view = (apex_b - s.position_mm).normalized();
    const Vector3d p1 = view.unitOrthogonal();
    const Vector3d tilt_axis = std::cos(psi) * p1 + std::sin(psi) * view.cross(p1);
    const Matrix3d jig = Eigen::AngleAxisd(tilt, tilt_axis).toRotationMatrix() *
                         Eigen::AngleAxisd(spin, view).toRotationMatrix() *
                         Eigen::Quaterniond::FromTwoVectors(kJigAxis, view).toRotationMatrix();
    Isometry3d target = Isometry3d::Identity();
    target.linear() = jig * flange_to_jig.transpose();
    target.translation() = apex_b;
    if (!SolveCandidateIk(model, target, &q)) {
      ++pool.rejected.ik_failed;
      continue;
    }
    WrapJoints(model, &q);
    ASSIGN_OR_RETURN(const Feasibility f, CheckFeasibility(model, options, flange_to_jig, q));
    if (!f.feasible) {
      switch (f.failed) {
        case Infeasibility::kJointLimits:
          ++pool.rejected.joint_limits;
          break;
        case Infeasibility::kOutsideVolume:
          ++pool.rejected.outside_volume;
          break;
        case Infeasibility::kSelfCollision:
          ++pool.rejected.self_collision;
          break;
        case Infeasibility::kIncidence:
        case Infeasibility::kNone:
          ++pool.rejected.incidence;
          break;
      }
      continue;
    }
    bool close = false;
    for (const Candidate& c : pool.feasible) {
      if (JointDistanceDeg(c.joints_deg, q) < options.min_joint_spacing_deg) {
        close = true;
        break;
      }
    }
    if (close) {
      ++pool.rejected.too_close;
      continue;
    }
    Candidate c;
    c.joints_deg = std::move(q);
    c.apex_mm = f.apex_mm;
    c.max_incidence_deg = *std::max_element(f.incidence_deg.begin(), f.incidence_deg.end());
    pool.feasible.push_back(std::move(c));
  }
  return pool;
}

}  // namespace calib::planning::internal
