#include "problem.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <numeric>
#include <optional>

#include "absl/strings/str_cat.h"
#include "calib/base/rotation.h"
#include "calib/base/units.h"
#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/jacobian.h"
#include "error_accumulator.h"

namespace calib::calibration::internal {

const char* const kTransformNames[kTransformParams + kJigRotationParams] = {
    "scanner_rx", "scanner_ry", "scanner_rz", "scanner_tx", "scanner_ty",
    "scanner_tz", "jig_rx",     "jig_ry",     "jig_rz"};

namespace {
using base::Skew;

// d log(exp(delta) exp(phi)) / d delta at delta = 0: the inverse of SO(3)'s left Jacobian
// at phi (a closed form; the identity for phi -> 0).
Eigen::Matrix3d InverseLeftJacobian(const Eigen::Vector3d& phi) {
  const double t = phi.norm();
  const Eigen::Matrix3d k = Skew(phi);
  if (t < 1e-6) return Eigen::Matrix3d::Identity() - 0.5 * k + (1.0 / 12.0) * k * k;
  const double c = 1.0 / (t * t) - (1.0 + std::cos(t)) / (2.0 * t * std::sin(t));
  return Eigen::Matrix3d::Identity() - 0.5 * k + c * k * k;
}

// `measured` relabelled to be nearest `model`: a scan cannot tell the cube corner's faces
// apart, so a measured orientation is known up to a cyclic permutation of its axes (the
// jig's 3-fold symmetry, feature/apex.h); the one of the three that is closest to the
// model's is the measurement of this jig's labelling.
Eigen::Matrix3d NearestRelabelling(const Eigen::Matrix3d& measured, const Eigen::Matrix3d& model) {
  Eigen::Matrix3d cycle;  // columns (x, y, z) -> (y, z, x)
  cycle << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  Eigen::Matrix3d best = measured, candidate = measured;
  double best_trace = (model.transpose() * measured).trace();
  for (int k = 0; k < 2; ++k) {
    candidate = candidate * cycle;
    const double t = (model.transpose() * candidate).trace();
    if (t > best_trace) {
      best_trace = t;
      best = candidate;
    }
  }
  return best;
}
}  // namespace

Problem MakeProblem(const std::vector<Observation>& observations, std::vector<int> poses,
                    PairMode pairs, MeasurementModel model, double orientation_weight_mm_per_deg,
                    int num_extra_markers) {
  Problem p;
  p.num_extra_markers = num_extra_markers;
  p.orientation_weight_mm_per_rad = orientation_weight_mm_per_deg * kRadToDeg;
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

namespace {
constexpr const char* kAxes[3] = {"x", "y", "z"};
}  // namespace

std::string ModelColumnName(int c, int num_links) {
  const int np = kinematics::NumParameters(num_links);
  if (c < np) return kinematics::ParameterName(c, num_links);
  return absl::StrCat("marker", (c - np) / 3 + 1, "_", kAxes[(c - np) % 3]);
}

const char* ModelColumnUnit(int c, int num_links) {
  return c < kinematics::NumParameters(num_links) ? kinematics::ParameterUnit(c, num_links) : "mm";
}

bool ModelColumnIsAngle(int c, int num_links) {
  return c < kinematics::NumParameters(num_links) && kinematics::ParameterIsAngle(c, num_links);
}

absl::StatusOr<int> ModelColumnIndex(const std::string& name, int num_links,
                                     int num_extra_markers) {
  const int np = kinematics::NumParameters(num_links);
  for (int c = np; c < np + 3 * num_extra_markers; ++c) {
    if (ModelColumnName(c, num_links) == name) return c;
  }
  absl::StatusOr<int> index = kinematics::ParameterIndex(name, num_links);
  if (index.ok() || num_extra_markers == 0) return index;
  return absl::InvalidArgumentError(absl::StrCat(index.status().message(),
                                                 ", or marker1_x ... marker", num_extra_markers,
                                                 "_z for the markers' offsets"));
}

State InitialState(const kinematics::RobotModel& nominal, const CalibrationOptions& options) {
  State state;
  state.robot = nominal;
  for (const auto& t : options.marker_offsets_mm)
    state.marker_offsets.emplace_back(t[0], t[1], t[2]);
  return state;
}

double ModelColumnValue(const State& state, int c) {
  const int n = state.robot.num_joints();
  const int np = kinematics::NumParameters(n);
  if (c < np) return kinematics::GetParameter(state.robot, c);
  return state.marker_offsets[static_cast<size_t>((c - np) / 3)][(c - np) % 3];
}

Eigen::Vector3d MarkerPosition(const kinematics::RobotModel& robot,
                               const std::vector<Eigen::Vector3d>& marker_offsets,
                               const Observation& o) {
  const Eigen::Isometry3d tool = kinematics::ToolPoseUnchecked(robot, o.joints_deg.data());
  if (o.marker == 0) return tool.translation();
  // The tool pose is the flange's rotation at the tool point: the flange origin is
  // tool.translation() - R tool_mm.
  return tool.translation() +
         tool.linear() * (marker_offsets[static_cast<size_t>(o.marker - 1)] - robot.tool_mm);
}

namespace {

// The pose model: per pose 3 position rows (as the position model) and 3 orientation rows
// w * log(R_model R_measured^T), R_model = R * R_flange(q) * R_jig.
void EvaluatePose(const Problem& problem, const State& state, Eigen::VectorXd* residuals,
                  Eigen::MatrixXd* jacobian) {
  const auto& obs = *problem.observations;
  const int n = state.robot.num_joints();
  const int np = problem.num_model_columns(n);  // no extra markers: refused by validation
  const int k = static_cast<int>(problem.poses.size());
  const double w = problem.orientation_weight_mm_per_rad;
  residuals->resize(problem.num_residuals());
  if (jacobian != nullptr) jacobian->setZero(problem.num_residuals(), problem.num_columns(n));
  kinematics::PoseJacobian jp;
  for (int i = 0; i < k; ++i) {
    const Observation& o = obs[static_cast<size_t>(problem.poses[static_cast<size_t>(i)])];
    Eigen::Isometry3d tool;
    if (jacobian != nullptr) {
      kinematics::ToolPoseAndJacobianUnchecked(state.robot, o.joints_deg.data(), &tool, &jp);
    } else {
      tool = kinematics::ToolPoseUnchecked(state.robot, o.joints_deg.data());
    }
    const Eigen::Vector3d rp = state.rotation * tool.translation();
    residuals->segment<3>(6 * i) = rp + state.translation - o.apex_mm;
    const Eigen::Matrix3d r_model = state.rotation * tool.linear() * state.jig_rotation;
    const Eigen::Matrix3d measured =
        NearestRelabelling(o.orientation.value_or(Eigen::Matrix3d::Identity()), r_model);
    const Eigen::Vector3d phi = base::RotationVector(r_model * measured.transpose());
    residuals->segment<3>(6 * i + 3) = w * phi;
    if (jacobian == nullptr) continue;
    const Eigen::Matrix3d d_log = w * InverseLeftJacobian(phi);
    jacobian->block(6 * i, 0, 3, np) = state.rotation * jp.topRows<3>();
    jacobian->block<3, 3>(6 * i, np) = -Skew(rp);
    jacobian->block<3, 3>(6 * i, np + 3) = Eigen::Matrix3d::Identity();
    // A small rotation delta (scanner frame, left) of R_model moves the residual by
    // d_log * delta: robot parameters rotate the flange by J_rot (base frame), so delta =
    // R J_rot; the scanner rotation increment is delta itself; the jig's right increment
    // eta gives delta = R_model eta. Translations do not rotate anything.
    jacobian->block(6 * i + 3, 0, 3, np) = d_log * state.rotation * jp.bottomRows<3>();
    jacobian->block<3, 3>(6 * i + 3, np) = d_log;
    jacobian->block<3, 3>(6 * i + 3, np + kTransformParams) = d_log * r_model;
  }
}

}  // namespace

void Evaluate(const Problem& problem, const State& state, Eigen::VectorXd* residuals,
              Eigen::MatrixXd* jacobian) {
  if (problem.model == MeasurementModel::kPose) {
    EvaluatePose(problem, state, residuals, jacobian);
    return;
  }
  const auto& obs = *problem.observations;
  const int n = state.robot.num_joints();
  const int np = kinematics::NumParameters(n);
  const int nm = problem.num_model_columns(n);
  const int k = static_cast<int>(problem.poses.size());
  // Marker m >= 1 is the tool point of the same arm with tool_mm = its offset: its
  // Jacobian is that arm's, with the tool columns moved to the marker's own columns.
  std::vector<kinematics::RobotModel> marker_robots(state.marker_offsets.size(), state.robot);
  for (size_t m = 0; m < marker_robots.size(); ++m) {
    marker_robots[m].tool_mm = state.marker_offsets[m];
  }
  std::vector<Eigen::Vector3d> pos(static_cast<size_t>(k));
  std::vector<Eigen::Matrix<double, 3, Eigen::Dynamic>> jac(jacobian ? static_cast<size_t>(k) : 0);
  for (int i = 0; i < k; ++i) {
    const Observation& o = obs[static_cast<size_t>(problem.poses[static_cast<size_t>(i)])];
    const kinematics::RobotModel& robot =
        o.marker == 0 ? state.robot : marker_robots[static_cast<size_t>(o.marker - 1)];
    if (jacobian == nullptr) {
      pos[static_cast<size_t>(i)] =
          kinematics::ToolPoseUnchecked(robot, o.joints_deg.data()).translation();
      continue;
    }
    kinematics::PositionJacobian jp;
    kinematics::ToolPositionAndJacobianUnchecked(robot, o.joints_deg.data(),
                                                 &pos[static_cast<size_t>(i)], &jp);
    Eigen::Matrix<double, 3, Eigen::Dynamic>& ji = jac[static_cast<size_t>(i)];
    ji.setZero(3, nm);
    ji.leftCols(np) = jp;
    if (o.marker > 0) {
      ji.middleCols<3>(np + 3 * (o.marker - 1)) = jp.rightCols<3>();
      ji.middleCols<3>(np - 3).setZero();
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
        jacobian->row(r).head(nm) = u * (jac[static_cast<size_t>(b)] - jac[static_cast<size_t>(a)]);
      }
    }
  } else {
    for (int i = 0; i < k; ++i) {
      const Observation& o = obs[static_cast<size_t>(problem.poses[static_cast<size_t>(i)])];
      const Eigen::Vector3d rp = state.rotation * pos[static_cast<size_t>(i)];
      residuals->segment<3>(3 * i) = rp + state.translation - o.apex_mm;
      if (jacobian != nullptr) {
        jacobian->block(3 * i, 0, 3, nm) = state.rotation * jac[static_cast<size_t>(i)];
        jacobian->block<3, 3>(3 * i, nm) = -Skew(rp);
        jacobian->block<3, 3>(3 * i, nm + 3) = Eigen::Matrix3d::Identity();
      }
    }
  }
}

namespace {

// The measured P_b - P_a of the distance pair (a, b) (local indices into problem.poses): its
// row of G is -u^T on b and +u^T on a, u = unit(P_b - P_a); no row when the points coincide.
Eigen::Vector3d MeasuredDifference(const Problem& problem, int a, int b) {
  const auto& obs = *problem.observations;
  return obs[static_cast<size_t>(problem.poses[static_cast<size_t>(b)])].apex_mm -
         obs[static_cast<size_t>(problem.poses[static_cast<size_t>(a)])].apex_mm;
}

}  // namespace

Eigen::MatrixXd TransposeTimesMeasurementJacobian(const Problem& problem,
                                                  const Eigen::MatrixXd& a) {
  const int k = static_cast<int>(problem.poses.size());
  if (problem.model != MeasurementModel::kDistance) return -a.transpose();
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(a.cols(), 3 * k);
  const int m = problem.num_residuals();
  for (int r = 0; r < m; ++r) {
    const auto [ia, ib] = problem.pair_list[static_cast<size_t>(r)];
    const Eigen::Vector3d d = MeasuredDifference(problem, ia, ib);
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
  if (problem.model != MeasurementModel::kDistance) return problem.num_residuals();
  double s = 0;
  for (const auto& [ia, ib] : problem.pair_list) {
    if (MeasuredDifference(problem, ia, ib).norm() > 0) s += 2.0;
  }
  return s;
}

int IndependentMeasurements(const Problem& problem, int cap) {
  if (problem.model != MeasurementModel::kDistance) return problem.num_residuals();
  const int k = static_cast<int>(problem.poses.size());
  if (k == 0) return 0;
  // Lower bound: the rows of a spanning forest are independent (a leaf's point is in no
  // other row of the forest).
  std::vector<int> root(static_cast<size_t>(k));
  std::iota(root.begin(), root.end(), 0);
  auto find = [&root](int i) {
    while (root[static_cast<size_t>(i)] != i) {
      i = root[static_cast<size_t>(i)] = root[static_cast<size_t>(root[static_cast<size_t>(i)])];
    }
    return i;
  };
  int forest = 0;
  for (const auto& [a, b] : problem.pair_list) {
    if (MeasuredDifference(problem, a, b).norm() <= 0) continue;  // no row in G
    const int ra = find(a), rb = find(b);
    if (ra != rb) {
      root[static_cast<size_t>(ra)] = rb;
      ++forest;
    }
  }
  if (forest > cap) return forest;
  // Exact (k <= cap + 1 points when the pairs connect them): the rank of G^T G, built from
  // the rows (u^T on b, -u^T on a), counting eigenvalues above 1e-10 of the largest (G's
  // singular values above 1e-5 of its largest).
  Eigen::MatrixXd gtg = Eigen::MatrixXd::Zero(3 * k, 3 * k);
  for (const auto& [a, b] : problem.pair_list) {
    const Eigen::Vector3d d = MeasuredDifference(problem, a, b);
    const double l = d.norm();
    if (l <= 0) continue;
    const Eigen::Matrix3d uu = (d / l) * (d / l).transpose();
    gtg.block<3, 3>(3 * a, 3 * a) += uu;
    gtg.block<3, 3>(3 * b, 3 * b) += uu;
    gtg.block<3, 3>(3 * a, 3 * b) -= uu;
    gtg.block<3, 3>(3 * b, 3 * a) -= uu;
  }
  const Eigen::VectorXd eig =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(gtg, Eigen::EigenvaluesOnly).eigenvalues();
  const double top = eig.maxCoeff();
  if (top <= 0) return 0;
  return static_cast<int>((eig.array() > 1e-10 * top).count());
}

void ApplyStep(const std::vector<int>& free, const Eigen::VectorXd& step, State* state) {
  const int n = state->robot.num_joints();
  const int nr = kinematics::NumParameters(n);
  const int np = nr + 3 * static_cast<int>(state->marker_offsets.size());
  Eigen::Vector3d dw = Eigen::Vector3d::Zero();
  Eigen::Vector3d eta = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < free.size(); ++i) {
    const int c = free[i];
    const double s = step[static_cast<Eigen::Index>(i)];
    if (c < nr) {
      const double v = kinematics::ParameterIsAngle(c, n) ? s * kRadToDeg : s;
      kinematics::SetParameter(state->robot, c, kinematics::GetParameter(state->robot, c) + v);
    } else if (c < np) {
      state->marker_offsets[static_cast<size_t>((c - nr) / 3)][(c - nr) % 3] += s;
    } else if (c < np + 3) {
      dw[c - np] = s;
    } else if (c < np + kTransformParams) {
      state->translation[c - np - 3] += s;
    } else {
      eta[c - np - kTransformParams] = s;
    }
  }
  if (dw.norm() > 0) {
    state->rotation =
        Eigen::AngleAxisd(dw.norm(), dw.normalized()).toRotationMatrix() * state->rotation;
  }
  if (eta.norm() > 0) {
    state->jig_rotation =
        state->jig_rotation * Eigen::AngleAxisd(eta.norm(), eta.normalized()).toRotationMatrix();
  }
}

void InitialTransform(const Problem& problem, State* state) {
  const auto& obs = *problem.observations;
  const int k = static_cast<int>(problem.poses.size());
  Eigen::Matrix3Xd src(3, k), dst(3, k);
  for (int i = 0; i < k; ++i) {
    const Observation& o = obs[static_cast<size_t>(problem.poses[static_cast<size_t>(i)])];
    src.col(i) = MarkerPosition(state->robot, state->marker_offsets, o);
    dst.col(i) = o.apex_mm;
  }
  const Eigen::Matrix4d t = Eigen::umeyama(src, dst, false);
  state->rotation = t.topLeftCorner<3, 3>();
  state->translation = t.topRightCorner<3, 1>();
  if (problem.model != MeasurementModel::kPose) return;
  // measured_k ~ R R_flange_k R_jig for every pose: R_jig ~ (R R_flange_k)^T measured_k,
  // each measurement relabelled to agree with the first pose's.
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  std::optional<Eigen::Matrix3d> first;
  for (int i = 0; i < k; ++i) {
    const Observation& o = obs[static_cast<size_t>(problem.poses[static_cast<size_t>(i)])];
    if (!o.orientation) continue;
    const Eigen::Matrix3d to_scanner =
        state->rotation * kinematics::ToolPoseUnchecked(state->robot, o.joints_deg.data()).linear();
    if (!first) first = to_scanner.transpose() * *o.orientation;
    sum += to_scanner.transpose() * NearestRelabelling(*o.orientation, to_scanner * *first);
  }
  state->jig_rotation = base::NearestRotation(sum);
}

ErrorStats DistanceStats(const kinematics::RobotModel& robot,
                         const std::vector<Eigen::Vector3d>& marker_offsets,
                         const std::vector<Observation>& observations, int reference,
                         const std::vector<int>& poses) {
  const Observation& ref = observations[static_cast<size_t>(reference)];
  const Eigen::Vector3d p_ref = MarkerPosition(robot, marker_offsets, ref);
  ErrorAccumulator errors;
  for (int idx : poses) {
    if (idx == reference) continue;
    const Observation& o = observations[static_cast<size_t>(idx)];
    const Eigen::Vector3d p = MarkerPosition(robot, marker_offsets, o);
    errors.Add((p - p_ref).norm() - (o.apex_mm - ref.apex_mm).norm());
  }
  return errors.Stats();
}

}  // namespace calib::calibration::internal
