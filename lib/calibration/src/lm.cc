// Levenberg-Marquardt on the distance (or position) residuals, optionally with a robust
// loss by iteratively reweighted least squares; Nielsen's damping update.
#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "fit.h"

namespace calib::calibration::internal {
namespace {

// Robust loss: rho(s) with s = r^2 and its IRLS weight rho'(s).
struct RobustLoss {
  Loss loss;
  double c;
  double Rho(double s) const {
    switch (loss) {
      case Loss::kHuber: {
        const double c2 = c * c;
        return s <= c2 ? s : 2 * c * std::sqrt(s) - c2;
      }
      case Loss::kCauchy:
        return c * c * std::log1p(s / (c * c));
      default:
        return s;
    }
  }
  double Weight(double s) const {
    switch (loss) {
      case Loss::kHuber:
        return s <= c * c ? 1.0 : c / std::sqrt(s);
      case Loss::kCauchy:
        return 1.0 / (1.0 + s / (c * c));
      default:
        return 1.0;
    }
  }
  double Cost(const Eigen::VectorXd& r) const {
    double sum = 0;
    for (Eigen::Index i = 0; i < r.size(); ++i) sum += Rho(r[i] * r[i]);
    return 0.5 * sum;
  }
};

// The residuals and Jacobian at the current state, weighted for the loss.
struct Linearisation {
  Eigen::VectorXd r;   // unweighted residuals
  Eigen::MatrixXd jw;  // weighted Jacobian of the free columns
  Eigen::VectorXd rw;  // weighted residuals

  void Update(const Problem& problem, const State& state, const std::vector<int>& free,
              const RobustLoss& loss) {
    Eigen::MatrixXd jfull;
    Evaluate(problem, state, &r, &jfull);
    jw = Columns(jfull, free);
    rw = r;
    if (loss.loss == Loss::kNone) return;
    for (Eigen::Index i = 0; i < r.size(); ++i) {
      const double w = std::sqrt(loss.Weight(r[i] * r[i]));
      rw[i] *= w;
      jw.row(i) *= w;
    }
  }
};

}  // namespace

double PredictedReduction(const Eigen::VectorXd& g, const Eigen::MatrixXd& a,
                          const Eigen::VectorXd& step) {
  return -(step.dot(g) + 0.5 * step.dot(a * step));
}

double DampingAfterAcceptedStep(double lambda, double rho) {
  return lambda * std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3));
}

FitOutput FitLm(const Problem& problem, State state, const std::vector<int>& free,
                const CalibrationOptions& opt, const Split& split,
                const ProgressCallback& progress) {
  FitOutput out;
  const RobustLoss loss{opt.loss, opt.loss_scale_mm};
  const int n = state.robot.num_joints();
  const auto& obs = *problem.observations;
  Linearisation lin;
  lin.Update(problem, state, free, loss);
  double cost = loss.Cost(lin.r);
  double lambda = 1e-4;
  double nu = 2.0;
  IterationRecord rec0;
  rec0.iteration = 0;
  rec0.rms_mm = Rms(lin.r);
  rec0.test_rms_mm = TestRms(state, obs, split);
  if (!Report(progress, &out, rec0)) return out;
  for (int it = 1; it <= opt.max_iterations; ++it) {
    out.iterations = it;
    const Eigen::VectorXd g = lin.jw.transpose() * lin.rw;
    if (g.cwiseAbs().maxCoeff() <= opt.gradient_tolerance) {
      out.converged = true;
      out.reason = absl::StrFormat("gradient max-norm %.3g <= gradient_tolerance %.3g",
                                   g.cwiseAbs().maxCoeff(), opt.gradient_tolerance);
      out.iterations = it - 1;
      break;
    }
    const Eigen::MatrixXd a = lin.jw.transpose() * lin.jw;
    Eigen::VectorXd d = a.diagonal().cwiseMax(1e-12 * a.diagonal().maxCoeff());
    Eigen::MatrixXd damped = a;
    damped.diagonal() += lambda * d;
    const Eigen::VectorXd step = damped.ldlt().solve(-g);
    if (StepIsTiny(state, free, step, opt.parameter_tolerance)) {
      out.converged = true;
      out.reason = absl::StrFormat("step %.3g <= parameter_tolerance * (|x| + tol)", step.norm());
      out.iterations = it - 1;
      break;
    }
    State trial = state;
    ApplyStep(free, step, &trial);
    Eigen::VectorXd rt;
    Evaluate(problem, trial, &rt, nullptr);
    const double cost_t = loss.Cost(rt);
    const double predicted = PredictedReduction(g, a, step);
    IterationRecord rec;
    rec.iteration = it;
    if (std::isfinite(cost_t) && cost_t < cost) {
      const double rho = predicted > 0 ? (cost - cost_t) / predicted : 1.0;
      const double rel = (cost - cost_t) / std::max(cost, 1e-300);
      state = trial;
      cost = cost_t;
      lin.Update(problem, state, free, loss);
      lambda = DampingAfterAcceptedStep(lambda, rho);
      nu = 2.0;
      rec.rms_mm = Rms(lin.r);
      rec.test_rms_mm = TestRms(state, obs, split);
      rec.step_norm = StepNormInterface(free, step, n, problem.num_model_columns(n));
      rec.lambda = lambda;
      rec.accepted = true;
      if (!Report(progress, &out, rec)) return out;
      if (rel <= opt.function_tolerance) {
        out.converged = true;
        out.reason = absl::StrFormat("relative cost decrease %.3g <= function_tolerance %.3g", rel,
                                     opt.function_tolerance);
        break;
      }
    } else {
      lambda *= nu;
      nu *= 2.0;
      rec.rms_mm = Rms(lin.r);
      rec.test_rms_mm = out.history.back().test_rms_mm;
      rec.step_norm = 0.0;
      rec.lambda = lambda;
      rec.accepted = false;
      if (!Report(progress, &out, rec)) return out;
      if (lambda > 1e14) {
        out.converged = true;
        out.reason = absl::StrFormat(
            "no step decreases the cost (lambda %.3g): minimum reached at numerical precision",
            lambda);
        break;
      }
    }
  }
  if (!out.converged) {
    out.reason = absl::StrCat("max_iterations (", opt.max_iterations, ") reached");
  }
  out.state = state;
  return out;
}

}  // namespace calib::calibration::internal
