// The paper's method (method.md Eqs. 11-16): squared reference distances linearised at the
// current parameters, steps dphi = A^+ b on the identifiable columns.
#include <Eigen/QR>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/kinematics/jacobian.h"
#include "fit.h"

namespace calib::calibration::internal {
namespace {

// Eqs. 13-14 for every pair: rows (p_b - p_a)^T (J_b - J_a) on the free columns, and
// b = (L^2 - l^2) / 2 with L the measured and l the model distance.
void LinearSystem(const Problem& problem, const State& state, const std::vector<int>& free,
                  Eigen::MatrixXd* a, Eigen::VectorXd* b) {
  const auto& obs = *problem.observations;
  const size_t k = problem.poses.size();
  const int m = static_cast<int>(problem.pair_list.size());
  std::vector<Eigen::Vector3d> p(k);
  std::vector<kinematics::PositionJacobian> jac(k);
  for (size_t i = 0; i < k; ++i) {
    kinematics::ToolPositionAndJacobianUnchecked(
        state.robot, obs[static_cast<size_t>(problem.poses[i])].joints_deg.data(), &p[i], &jac[i]);
  }
  a->resize(m, static_cast<Eigen::Index>(free.size()));
  b->resize(m);
  for (int r = 0; r < m; ++r) {
    const auto [ia, ib] = problem.pair_list[static_cast<size_t>(r)];
    const auto pa = static_cast<size_t>(ia), pb = static_cast<size_t>(ib);
    const Eigen::Vector3d dl = p[pb] - p[pa];
    const double big_l = (obs[static_cast<size_t>(problem.poses[pb])].apex_mm -
                          obs[static_cast<size_t>(problem.poses[pa])].apex_mm)
                             .norm();
    const Eigen::RowVectorXd row = dl.transpose() * (jac[pb] - jac[pa]);
    for (size_t c = 0; c < free.size(); ++c) (*a)(r, static_cast<Eigen::Index>(c)) = row[free[c]];
    (*b)[r] = 0.5 * (big_l * big_l - dl.squaredNorm());
  }
}

// Eq. 16: dphi = A^+ b (column-scaled for conditioning; the scaling does not change the
// least-squares solution when A has full column rank).
Eigen::VectorXd PseudoInverseStep(const Eigen::MatrixXd& a, const Eigen::VectorXd& b) {
  const Eigen::VectorXd scale = a.colwise().norm().transpose().cwiseMax(1e-300);
  const Eigen::MatrixXd as = a * scale.cwiseInverse().asDiagonal();
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(as);
  cod.setThreshold(1e-12);
  return (cod.solve(b).array() / scale.array()).matrix();
}

}  // namespace

FitOutput FitPaper(const Problem& problem, State state, const std::vector<int>& free,
                   const CalibrationOptions& opt, const Split& split,
                   const ProgressCallback& progress) {
  FitOutput out;
  const auto& obs = *problem.observations;
  const int n = state.robot.num_joints();
  auto residual_rms = [&](const State& st) {
    Eigen::VectorXd r;
    Evaluate(problem, st, &r, nullptr);
    return Rms(r);
  };
  IterationRecord rec0;
  rec0.rms_mm = residual_rms(state);
  rec0.test_rms_mm = TestRms(state, obs, split);
  if (!Report(progress, &out, rec0)) return out;
  Eigen::MatrixXd a;
  Eigen::VectorXd b;
  for (int it = 1; it <= opt.max_iterations; ++it) {
    out.iterations = it;
    LinearSystem(problem, state, free, &a, &b);
    const Eigen::VectorXd step = PseudoInverseStep(a, b);
    ApplyStep(free, step, &state);
    IterationRecord rec;
    rec.iteration = it;
    rec.rms_mm = residual_rms(state);
    rec.test_rms_mm = TestRms(state, obs, split);
    rec.step_norm = StepNormInterface(free, step, n, problem.num_model_columns(n));
    if (!Report(progress, &out, rec)) return out;
    if (!std::isfinite(rec.rms_mm)) {
      out.reason = "the iteration diverged (non-finite residuals)";
      break;
    }
    if (StepIsTiny(state, free, step, opt.parameter_tolerance)) {
      out.converged = true;
      out.reason = absl::StrFormat("step %.3g <= parameter_tolerance * (|x| + tol)", step.norm());
      break;
    }
  }
  if (!out.converged && out.reason.empty()) {
    out.reason = absl::StrCat("max_iterations (", opt.max_iterations, ") reached");
  }
  out.state = state;
  return out;
}

}  // namespace calib::calibration::internal
