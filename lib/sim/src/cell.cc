#include "calib/sim/cell.h"

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/random.h"
#include "calib/base/rotation.h"
#include "calib/base/status_macros.h"
#include "calib/base/units.h"
#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/jacobian.h"
#include "calib/kinematics/presets.h"
#include "calib/kinematics/tool_pose_ik.h"

namespace calib::sim {
namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;

double MinJointSingularValue(const kinematics::RobotModel& model, const std::vector<double>& q) {
  auto jp = kinematics::ToolPoseJacobian(model, q);
  Eigen::MatrixXd jq(6, model.num_joints());
  for (int k = 0; k < model.num_joints(); ++k) {
    jq.col(k) = jp->col(kinematics::JointParameterIndex(model, k));
    if (model.links[static_cast<size_t>(k)].prismatic()) jq.col(k) *= 1000.0;  // per metre
  }
  jq.topRows(3) /= 500.0;  // per 500 mm of lever
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(jq);
  return svd.singularValues().tail(1)[0];
}

}  // namespace

namespace {
// The bracket's nominal offsets and the simulated part's errors (mm).
const Vector3d kBracketNominal[4] = {{60, 0, 40}, {-30, 50, 70}, {-30, -50, 70}, {0, 0, 120}};
const Vector3d kBracketError[4] = {
    {0.4, -0.3, 0.5}, {-0.2, 0.6, -0.5}, {0.7, 0.2, 0.3}, {-0.3, -0.4, 0.8}};
}  // namespace

Vector3d BracketMarkerNominalMm(int marker) {
  return kBracketNominal[std::clamp(marker, 1, 4) - 1];
}

Vector3d BracketMarkerTrueMm(int marker) {
  const int m = std::clamp(marker, 1, 4) - 1;
  return kBracketNominal[m] + kBracketError[m];
}

Matrix3d DefaultFlangeToJig() {
  return Eigen::Quaterniond::FromTwoVectors(Vector3d::Ones().normalized(), Vector3d::UnitZ())
      .toRotationMatrix();
}

absl::Status CellOptions::Validate() const {
  auto bad = [](const std::string& m) { return absl::InvalidArgumentError(m); };
  if (num_poses < 3 || num_poses > 100000) {
    return bad(absl::StrCat("num_poses must be in [3, 100000], got ", num_poses));
  }
  if (!(working_distance_mm > 50 && working_distance_mm < 10000)) {
    return bad(
        absl::StrFormat("working_distance_mm must be in (50, 10000), got %g", working_distance_mm));
  }
  if (!(field_mm > 1 && field_mm < 10000)) {
    return bad(absl::StrFormat("field_mm must be in (1, 10000), got %g", field_mm));
  }
  if (!(field_fill > 0 && field_fill <= 1)) {
    return bad(absl::StrFormat("field_fill must be in (0, 1], got %g", field_fill));
  }
  if (!(depth_range_mm >= 0 && depth_range_mm < working_distance_mm)) {
    return bad(absl::StrFormat("depth_range_mm must be in [0, working_distance_mm), got %g",
                               depth_range_mm));
  }
  if (!(max_tilt_deg >= 0 && max_tilt_deg <= 60)) {
    return bad(absl::StrFormat("max_tilt_deg must be in [0, 60], got %g", max_tilt_deg));
  }
  if (!(max_spin_deg >= 0 && max_spin_deg <= 180)) {
    return bad(absl::StrFormat("max_spin_deg must be in [0, 180], got %g", max_spin_deg));
  }
  if (!(max_face_angle_deg > 0 && max_face_angle_deg <= 90)) {
    return bad(
        absl::StrFormat("max_face_angle_deg must be in (0, 90], got %g", max_face_angle_deg));
  }
  if (repeat_poses < 0 || repeat_poses > num_poses) {
    return bad(absl::StrFormat("repeat_poses must be in [0, num_poses = %d], got %d", num_poses,
                               repeat_poses));
  }
  if (repeats < 1 || repeats > 1000) {
    return bad(absl::StrCat("repeats must be in [1, 1000], got ", repeats));
  }
  if (!(joint_noise_deg >= 0 && joint_noise_deg < 10)) {
    return bad(absl::StrFormat("joint_noise_deg must be in [0, 10), got %g", joint_noise_deg));
  }
  if (marker_offsets_mm.size() > 16) {
    return bad(
        absl::StrFormat("marker_offsets_mm has %d markers, at most 16", marker_offsets_mm.size()));
  }
  for (const Eigen::Vector3d& t : marker_offsets_mm) {
    if (!t.allFinite() || t.norm() > 10000) {
      return bad("marker_offsets_mm: each offset must be finite and within 10 m");
    }
  }
  if (!(apex_noise_mm >= 0 && apex_noise_mm < 100)) {
    return bad(absl::StrFormat("apex_noise_mm must be in [0, 100), got %g", apex_noise_mm));
  }
  if (!flange_to_jig.isZero(0) &&
      !(flange_to_jig.allFinite() &&
        (flange_to_jig * flange_to_jig.transpose() - Matrix3d::Identity()).norm() < 1e-9 &&
        flange_to_jig.determinant() > 0)) {
    return bad("flange_to_jig must be a rotation matrix (or zero for the default)");
  }
  if (scanner_from_base && !scanner_from_base->matrix().allFinite()) {
    return bad("scanner_from_base is not finite");
  }
  if (render_scans || scan.warp_mm != 0.0) {
    RETURN_IF_ERROR(jig.Validate());
    RETURN_IF_ERROR(scan.Validate());
  }
  return absl::OkStatus();
}

CellOptions RealisticCellOptions() {
  CellOptions o;
  o.joint_noise_deg = 0.001;
  o.gravity_sag = Rb5_850GravitySag();
  o.scan = RealisticScanOptions();
  return o;
}

absl::StatusOr<VirtualCell> SimulateCell(const CellOptions& options) {
  RETURN_IF_ERROR(options.Validate());
  VirtualCell cell;
  cell.nominal = options.nominal.links.empty() ? kinematics::Rb5_850() : options.nominal;
  cell.true_model =
      options.true_model.links.empty() ? kinematics::Rb5_850Table3() : options.true_model;
  if (auto s = cell.nominal.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("nominal model: ", s.message()));
  }
  if (auto s = cell.true_model.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("true model: ", s.message()));
  }
  if (auto s = options.gravity_sag.Validate(cell.true_model); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("gravity_sag (true model): ", s.message()));
  }
  const int n = cell.nominal.num_joints();
  if (cell.true_model.num_joints() != n) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "the true model has %d joints, the nominal %d", cell.true_model.num_joints(), n));
  }
  std::vector<double> home = options.home_joints_deg;
  if (home.empty()) {
    if (n != 6) {
      return absl::InvalidArgumentError(
          "home_joints_deg is required for a model that does not have 6 joints");
    }
    home = {0, 0, 80, 105, -90, 0};
  }
  if (static_cast<int>(home.size()) != n) {
    return absl::InvalidArgumentError(
        absl::StrFormat("home_joints_deg has %d values, the model has %d joints", home.size(), n));
  }
  cell.flange_to_jig =
      options.flange_to_jig.isZero(0) ? DefaultFlangeToJig() : options.flange_to_jig;
  const Vector3d axis_jig = Vector3d::Ones().normalized();  // apex -> base, jig frame

  // Scanner placement.
  const Isometry3d home_tool = kinematics::ToolPoseUnchecked(cell.nominal, home.data());
  if (options.scanner_from_base) {
    cell.scanner_from_base = *options.scanner_from_base;
  } else {
    const Vector3d view = (home_tool.linear() * cell.flange_to_jig * axis_jig).normalized();
    const Vector3d origin = home_tool.translation() - options.working_distance_mm * view;
    cell.scanner_from_base = base::LookAlongFrame(origin, view).inverse();
  }
  const Isometry3d& t_sb = cell.scanner_from_base;
  const Matrix3d home_jig_s = t_sb.linear() * home_tool.linear() * cell.flange_to_jig;
  const Vector3d home_view_s = (home_jig_s * axis_jig).normalized();

  std::mt19937_64 rng(options.seed);
  // The markers' noise: a stream of its own, so the cell is the same with and without them.
  std::mt19937_64 marker_rng(options.seed ^ 0x6A09E667F3BCC909ULL);
  std::normal_distribution<double> marker_gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double half_lat = 0.5 * options.field_mm * options.field_fill;
  const double wd = options.working_distance_mm;
  const double half_depth = 0.5 * options.depth_range_mm;
  const double cos_face = std::cos(options.max_face_angle_deg * kDegToRad);
  const int max_tries = 200 * options.num_poses;
  int tries = 0;
  while (static_cast<int>(cell.poses.size()) < options.num_poses && tries < max_tries) {
    ++tries;
    // Target apex and jig orientation in the scanner frame.
    // Drawn z, y, x in this order on every compiler (calib/base/random.h says why).
    const Vector3d unit_box = base::DrawVector3(uni, rng);
    const Vector3d apex_s(half_lat * (2 * unit_box.x() - 1), half_lat * (2 * unit_box.y() - 1),
                          wd + half_depth * (2 * unit_box.z() - 1));
    const Vector3d view = apex_s.normalized();
    const double spin = options.max_spin_deg * (2 * uni(rng) - 1) * kDegToRad;
    const double tilt = options.max_tilt_deg * uni(rng) * kDegToRad;
    const double psi = 2 * std::numbers::pi * uni(rng);
    const Vector3d p1 = view.unitOrthogonal();
    const Vector3d tilt_axis = std::cos(psi) * p1 + std::sin(psi) * view.cross(p1);
    const Matrix3d target_jig_s =
        Eigen::AngleAxisd(tilt, tilt_axis).toRotationMatrix() *
        Eigen::Quaterniond::FromTwoVectors(home_view_s, view).toRotationMatrix() *
        Eigen::AngleAxisd(spin, home_view_s).toRotationMatrix() * home_jig_s;
    Isometry3d target_tool_b = Isometry3d::Identity();
    target_tool_b.linear() =
        t_sb.linear().transpose() * target_jig_s * cell.flange_to_jig.transpose();
    target_tool_b.translation() = t_sb.inverse() * apex_s;
    std::vector<double> q = home;
    if (!kinematics::SolveToolPoseIk(cell.nominal, target_tool_b, &q)) {
      ++cell.rejected_candidates;
      continue;
    }
    if (!kinematics::CheckJointLimits(cell.nominal, q).ok() ||
        MinJointSingularValue(cell.nominal, q) < 0.02) {
      ++cell.rejected_candidates;
      continue;
    }
    // The true arm at these joints: sagged under gravity when enabled.
    absl::StatusOr<std::vector<double>> q_true =
        SaggedJoints(cell.true_model, q, options.gravity_sag);
    if (!q_true.ok()) return q_true.status();
    const Isometry3d true_tool_b = kinematics::ToolPoseUnchecked(cell.true_model, q_true->data());
    const Vector3d true_apex_s = t_sb * true_tool_b.translation();
    feature::JigPose jig_pose;
    jig_pose.apex_mm = true_apex_s;
    jig_pose.rotation = t_sb.linear() * true_tool_b.linear() * cell.flange_to_jig;
    bool ok = std::abs(true_apex_s.x()) <= 0.5 * options.field_mm &&
              std::abs(true_apex_s.y()) <= 0.5 * options.field_mm &&
              std::abs(true_apex_s.z() - wd) <= half_depth + 50.0;
    const Vector3d to_scanner = -true_apex_s.normalized();
    for (int f = 0; f < 3 && ok; ++f) ok = jig_pose.FaceNormal(f).dot(to_scanner) >= cos_face;
    if (!ok) {
      ++cell.rejected_candidates;
      continue;
    }
    CellPose pose;
    pose.pose_id = static_cast<std::int32_t>(cell.poses.size() + 1);
    pose.true_joints_deg = *q_true;
    pose.joints_deg = q;
    for (double& v : pose.joints_deg) v += options.joint_noise_deg * gauss(rng);
    pose.true_apex_mm = true_apex_s;
    pose.measured_apex_mm = WarpPoint(
        options.scan, true_apex_s + options.apex_noise_mm * base::DrawVector3(gauss, rng));
    pose.true_jig_pose = jig_pose;
    const Vector3d flange_b =
        true_tool_b.translation() - true_tool_b.linear() * cell.true_model.tool_mm;
    for (const Vector3d& t : options.marker_offsets_mm) {
      const Vector3d true_s = t_sb * (flange_b + true_tool_b.linear() * t);
      pose.true_markers_mm.push_back(true_s);
      pose.measured_markers_mm.push_back(true_s + options.apex_noise_mm *
                                                      base::DrawVector3(marker_gauss, marker_rng));
    }
    if (options.render_scans) {
      ScanOptions so = options.scan;
      so.seed = options.scan.seed * 1000003ULL + cell.poses.size();
      auto scan = RenderScan(options.jig, {jig_pose}, so);
      if (!scan.ok()) {
        return absl::Status(scan.status().code(), absl::StrCat("rendering pose ", pose.pose_id,
                                                               ": ", scan.status().message()));
      }
      pose.scan = std::move(*scan);
    }
    cell.poses.push_back(std::move(pose));
  }
  if (static_cast<int>(cell.poses.size()) < options.num_poses) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "found only %d of %d valid poses in %d tries (IK failures, joint limits, field or face "
        "visibility); widen field_mm / max_tilt_deg or check home_joints_deg",
        cell.poses.size(), options.num_poses, tries));
  }
  // Repeated measurements of the first repeat_poses poses, from their own stream.
  std::mt19937_64 repeat_rng(options.seed ^ 0x9E3779B97F4A7C15ULL);
  std::normal_distribution<double> repeat_gauss(0.0, 1.0);
  for (int k = 0; k < options.repeat_poses; ++k) {
    for (int m = 1; m < options.repeats; ++m) {
      CellPose pose = cell.poses[static_cast<std::size_t>(k)];
      pose.pose_id = static_cast<std::int32_t>(cell.poses.size() + 1);
      pose.measured_apex_mm = WarpPoint(
          options.scan,
          pose.true_apex_mm + options.apex_noise_mm * base::DrawVector3(repeat_gauss, repeat_rng));
      for (size_t i = 0; i < pose.true_markers_mm.size(); ++i) {
        pose.measured_markers_mm[i] =
            pose.true_markers_mm[i] +
            options.apex_noise_mm * base::DrawVector3(marker_gauss, marker_rng);
      }
      pose.scan.reset();
      if (options.render_scans) {
        ScanOptions so = options.scan;
        so.seed = options.scan.seed * 1000003ULL + cell.poses.size();
        auto scan = RenderScan(options.jig, {pose.true_jig_pose}, so);
        if (!scan.ok()) {
          return absl::Status(scan.status().code(), absl::StrCat("rendering pose ", pose.pose_id,
                                                                 ": ", scan.status().message()));
        }
        pose.scan = std::move(*scan);
      }
      cell.poses.push_back(std::move(pose));
    }
  }
  return cell;
}

}  // namespace calib::sim
