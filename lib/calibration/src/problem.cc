#include "problem.h"

#include <Eigen/Geometry>
#include <cmath>

#include "calib/base/units.h"
#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/jacobian.h"

namespace calib::calibration::internal {

const char* const kTransformNames[kTransformParams] = {"scanner_rx", "scanner_ry", "scanner_rz",
                                                       "scanner_tx", "scanner_ty", "scanner_tz"};

namespace {
Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}
}  // namespace

Problem MakeProblem(const std::vector<Observation>& observations, std::vector<int> poses,
                    PairMode pairs, MeasurementModel model) {
  Problem p;
  p.observations = &observations;
  p.poses = std::move(poses);
  p.pairs = pairs;
  p.model = model;
  const int k = static_cast<int>(p.poses.size());
  if (pairs == PairMode::kReferencePose) {
    for (int j = 1; j < k; ++j) p.pair_list.emplace_back(0, j);
  } else {
    for (int i = 0; i < k; ++i) {
      for (int j = i + 1; j < k; ++j) p.pair_list.emplace_back(i, j);
    }
  }
  return p;
}

void Evaluate(const Problem& problem, const State& state, Eigen::VectorXd* residuals,
              Eigen::MatrixXd* jacobian) {
  const auto& obs = *problem.observations;
  const int n = state.robot.num_joints();
  const int np = kinematics::NumParameters(n);
  const int k = static_cast<int>(problem.poses.size());
  std::vector<Eigen::Vector3d> pos(static_cast<size_t>(k));
  std::vector<kinematics::PositionJacobian> jac(jacobian ? static_cast<size_t>(k) : 0);
  for (int i = 0; i < k; ++i) {
    const Observation& o = obs[static_cast<size_t>(problem.poses[static_cast<size_t>(i)])];
    if (jacobian != nullptr) {
      kinematics::ToolPositionAndJacobianUnchecked(state.robot, o.joints_deg.data(),
                                                   &pos[static_cast<size_t>(i)],
                                                   &jac[static_cast<size_t>(i)]);
    } else {
      pos[static_cast<size_t>(i)] =
          kinematics::ToolPoseUnchecked(state.robot, o.joints_deg.data()).translation();
    }
  }
  const int m = problem.num_residuals();
  residuals->resize(m);
  if (jacobian != nullptr) jacobian->setZero(m, problem.num_columns(n));
  if (problem.model == MeasurementModel::kDistance) {
    for (int r = 0; r < m; ++r) {
      const auto [a, b] = problem.pair_list[static_cast<size_t>(r)];
      const Eigen::Vector3d& pa =
          obs[static_cast<size_t>(problem.poses[static_cast<size_t>(a)])].apex_mm;
      const Eigen::Vector3d& pb =
          obs[static_cast<size_t>(problem.poses[static_cast<size_t>(b)])].apex_mm;
      const Eigen::Vector3d d = pos[static_cast<size_t>(b)] - pos[static_cast<size_t>(a)];
      const double l = d.norm();
      (*residuals)[r] = l - (pb - pa).norm();
      if (jacobian != nullptr && l > 1e-12) {
        const Eigen::RowVector3d u = (d / l).transpose();
        jacobian->row(r).head(np) = u * (jac[static_cast<size_t>(b)] - jac[static_cast<size_t>(a)]);
      }
    }
  } else {
    for (int i = 0; i < k; ++i) {
      const Observation& o = obs[static_cast<size_t>(problem.poses[static_cast<size_t>(i)])];
      const Eigen::Vector3d rp = state.rotation * pos[static_cast<size_t>(i)];
      residuals->segment<3>(3 * i) = rp + state.translation - o.apex_mm;
      if (jacobian != nullptr) {
        jacobian->block(3 * i, 0, 3, np) = state.rotation * jac[static_cast<size_t>(i)];
        jacobian->block<3, 3>(3 * i, np) = -Skew(rp);
        jacobian->block<3, 3>(3 * i, np + 3) = Eigen::Matrix3d::Identity();
      }
    }
  }
}

Eigen::MatrixXd TransposeTimesMeasurementJacobian(const Problem& problem,
                                                  const Eigen::MatrixXd& a) {
  const auto& obs = *problem.observations;
  const int k = static_cast<int>(problem.poses.size());
  if (problem.model == MeasurementModel::kPosition) return -a.transpose();
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(a.cols(), 3 * k);
  const int m = problem.num_residuals();
  for (int r = 0; r < m; ++r) {
    const auto [ia, ib] = problem.pair_list[static_cast<size_t>(r)];
    const Eigen::Vector3d d =
        obs[static_cast<size_t>(problem.poses[static_cast<size_t>(ib)])].apex_mm -
        obs[static_cast<size_t>(problem.poses[static_cast<size_t>(ia)])].apex_mm;
    const double l = d.norm();
    if (l <= 0) continue;
    // residual = l_model - |P_b - P_a|: d/dP_b = -u^T, d/dP_a = +u^T.
    const Eigen::RowVector3d u = (d / l).transpose();
    const Eigen::VectorXd col = a.row(r).transpose();
    out.middleCols<3>(3 * ib).noalias() -= col * u;
    out.middleCols<3>(3 * ia).noalias() += col * u;
  }
  return out;
}

double MeasurementJacobianSquaredNorm(const Problem& problem) {
  const auto& obs = *problem.observations;
  if (problem.model == MeasurementModel::kPosition) return problem.num_residuals();
  double s = 0;
  for (const auto& [ia, ib] : problem.pair_list) {
    const Eigen::Vector3d d =
        obs[static_cast<size_t>(problem.poses[static_cast<size_t>(ib)])].apex_mm -
        obs[static_cast<size_t>(problem.poses[static_cast<size_t>(ia)])].apex_mm;
    if (d.norm() > 0) s += 2.0;
  }
  return s;
}

void ApplyStep(const std::vector<int>& free, const Eigen::VectorXd& step, State* state) {
  const int n = state->robot.num_joints();
  const int np = kinematics::NumParameters(n);
  Eigen::Vector3d dw = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < free.size(); ++i) {
    const int c = free[i];
    const double s = step[static_cast<Eigen::Index>(i)];
    if (c < np) {
      const double v = kinematics::ParameterIsAngle(c, n) ? s * kRadToDeg : s;
      kinematics::SetParameter(state->robot, c, kinematics::GetParameter(state->robot, c) + v);
    } else if (c < np + 3) {
      dw[c - np] = s;
    } else {
      state->translation[c - np - 3] += s;
    }
  }
  if (dw.norm() > 0) {
    state->rotation =
        Eigen::AngleAxisd(dw.norm(), dw.normalized()).toRotationMatrix() * state->rotation;
  }
}

void InitialTransform(const Problem& problem, State* state) {
  const auto& obs = *problem.observations;
  const int k = static_cast<int>(problem.poses.size());
  Eigen::Matrix3Xd src(3, k), dst(3, k);
  for (int i = 0; i < k; ++i) {
    const Observation& o = obs[static_cast<size_t>(problem.poses[static_cast<size_t>(i)])];
    src.col(i) = kinematics::ToolPoseUnchecked(state->robot, o.joints_deg.data()).translation();
    dst.col(i) = o.apex_mm;
  }
  const Eigen::Matrix4d t = Eigen::umeyama(src, dst, false);
  state->rotation = t.topLeftCorner<3, 3>();
  state->translation = t.topRightCorner<3, 1>();
}

ErrorStats DistanceStats(const kinematics::RobotModel& robot,
                         const std::vector<Observation>& observations, int reference,
                         const std::vector<int>& poses) {
  ErrorStats s;
  const Observation& ref = observations[static_cast<size_t>(reference)];
  const Eigen::Vector3d p_ref =
      kinematics::ToolPoseUnchecked(robot, ref.joints_deg.data()).translation();
  double sum = 0, sum2 = 0;
  for (int idx : poses) {
    if (idx == reference) continue;
    const Observation& o = observations[static_cast<size_t>(idx)];
    const Eigen::Vector3d p =
        kinematics::ToolPoseUnchecked(robot, o.joints_deg.data()).translation();
    const double e = std::abs((p - p_ref).norm() - (o.apex_mm - ref.apex_mm).norm());
    s.max_abs_mm = std::max(s.max_abs_mm, e);
    sum += e;
    sum2 += e * e;
    ++s.count;
  }
  if (s.count > 0) {
    s.mean_abs_mm = sum / s.count;
    s.rms_mm = std::sqrt(sum2 / s.count);
  }
  return s;
}

}  // namespace calib::calibration::internal
