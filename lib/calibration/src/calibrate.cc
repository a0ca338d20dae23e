#include "calib/calibration/calibrate.h"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/calibration/identifiability.h"
#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/jacobian.h"
#include "problem.h"

namespace calib::calibration {
namespace internal {

namespace {
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
}  // namespace

absl::Status ValidateInput(const kinematics::RobotModel& nominal,
                           const std::vector<Observation>& observations,
                           const CalibrationOptions& options) {
  if (auto s = options.Validate(); !s.ok()) return s;
  if (auto s = nominal.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("nominal model: ", s.message()));
  }
  const int n = nominal.num_joints();
  std::set<std::string> ids;
  for (size_t i = 0; i < observations.size(); ++i) {
    const Observation& o = observations[i];
    const std::string who = o.pose_id.empty() ? absl::StrCat("observation ", i)
                                              : absl::StrCat("pose '", o.pose_id, "'");
    if (o.pose_id.empty()) {
      return absl::InvalidArgumentError(absl::StrCat(who, " has an empty pose_id"));
    }
    if (!ids.insert(o.pose_id).second) {
      return absl::InvalidArgumentError(absl::StrCat("duplicate pose_id '", o.pose_id, "'"));
    }
    if (static_cast<int>(o.joints_deg.size()) != n) {
      return absl::InvalidArgumentError(
          absl::StrFormat("%s has %d joint values, the model '%s' has %d joints", who,
                          o.joints_deg.size(), nominal.name, n));
    }
    for (int j = 0; j < n; ++j) {
      if (!std::isfinite(o.joints_deg[static_cast<size_t>(j)])) {
        return absl::InvalidArgumentError(
            absl::StrFormat("%s: joint q%d is not finite", who, j + 1));
      }
    }
    if (!o.apex_mm.allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat(who, ": apex_mm is not finite"));
    }
    if (options.check_joint_limits) {
      if (auto s = kinematics::CheckJointLimits(nominal, o.joints_deg); !s.ok()) {
        return absl::InvalidArgumentError(
            absl::StrCat(who, ": ", s.message(), " (set check_joint_limits = false to allow)"));
      }
    }
  }
  if (options.min_pose_separation_deg > 0) {
    for (size_t a = 0; a < observations.size(); ++a) {
      for (size_t b = a + 1; b < observations.size(); ++b) {
        double dmax = 0;
        for (int j = 0; j < n; ++j) {
          dmax = std::max(dmax, std::abs(observations[a].joints_deg[static_cast<size_t>(j)] -
                                         observations[b].joints_deg[static_cast<size_t>(j)]));
        }
        if (dmax < options.min_pose_separation_deg) {
          return absl::InvalidArgumentError(absl::StrFormat(
              "poses '%s' and '%s' are nearly the same (joints differ by at most %.3g deg < "
              "min_pose_separation_deg %.3g); remove one or use distinct poses",
              observations[a].pose_id, observations[b].pose_id, dmax,
              options.min_pose_separation_deg));
        }
      }
    }
  }
  return absl::OkStatus();
}

absl::Status ParseParameterLists(const CalibrationOptions& options, int num_links,
                                 std::vector<bool>* pinned, std::vector<bool>* freed) {
  const int np = kinematics::NumParameters(num_links);
  pinned->assign(static_cast<size_t>(np), false);
  freed->assign(static_cast<size_t>(np), false);
  for (const auto& name : options.pinned_parameters) {
    auto idx = kinematics::ParameterIndex(name, num_links);
    if (!idx.ok())
      return absl::InvalidArgumentError(
          absl::StrCat("pinned_parameters: ", idx.status().message()));
    (*pinned)[static_cast<size_t>(*idx)] = true;
  }
  for (const auto& name : options.freed_parameters) {
    auto idx = kinematics::ParameterIndex(name, num_links);
    if (!idx.ok())
      return absl::InvalidArgumentError(absl::StrCat("freed_parameters: ", idx.status().message()));
    (*freed)[static_cast<size_t>(*idx)] = true;
  }
  return absl::OkStatus();
}

namespace {

struct Split {
  int reference = 0;
  std::vector<int> train;  // includes the reference, first
  std::vector<int> test;
};

absl::StatusOr<Split> MakeSplit(const std::vector<Observation>& obs, const SplitOptions& opt) {
  std::map<std::string, int> index;
  for (size_t i = 0; i < obs.size(); ++i) index[obs[i].pose_id] = static_cast<int>(i);
  auto find = [&](const std::string& id, const char* field) -> absl::StatusOr<int> {
    auto it = index.find(id);
    if (it == index.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat("split.", field, ": unknown pose id '", id, "'"));
    }
    return it->second;
  };
  Split s;
  if (obs.empty())
    return absl::FailedPreconditionError("no observations: at least 4 poses are needed");
  if (!opt.reference_pose_id.empty()) {
    auto r = find(opt.reference_pose_id, "reference_pose_id");
    if (!r.ok()) return r.status();
    s.reference = *r;
  }
  if (!opt.train_pose_ids.empty() || !opt.test_pose_ids.empty()) {
    std::set<int> train, test;
    for (const auto& id : opt.train_pose_ids) {
      auto r = find(id, "train_pose_ids");
      if (!r.ok()) return r.status();
      train.insert(*r);
    }
    for (const auto& id : opt.test_pose_ids) {
      auto r = find(id, "test_pose_ids");
      if (!r.ok()) return r.status();
      test.insert(*r);
    }
    if (opt.train_pose_ids.empty()) {  // only a test list: the rest trains
      for (int i = 0; i < static_cast<int>(obs.size()); ++i) {
        if (!test.count(i)) train.insert(i);
      }
    }
    if (opt.reference_pose_id.empty()) {
      // The first training pose in input order.
      s.reference = *train.begin();
    }
    if (test.count(s.reference)) {
      return absl::InvalidArgumentError(
          absl::StrCat("the reference pose '", obs[static_cast<size_t>(s.reference)].pose_id,
                       "' is in split.test_pose_ids; it must be a training pose"));
    }
    train.insert(s.reference);
    s.train.push_back(s.reference);
    for (int i : train) {
      if (i != s.reference) s.train.push_back(i);
    }
    s.test.assign(test.begin(), test.end());
    return s;
  }
  std::vector<int> others;
  for (int i = 0; i < static_cast<int>(obs.size()); ++i) {
    if (i != s.reference) others.push_back(i);
  }
  const int n_test =
      static_cast<int>(std::lround(opt.test_fraction * static_cast<double>(others.size())));
  std::mt19937_64 rng(opt.seed);
  std::vector<int> shuffled = others;
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  std::set<int> test(shuffled.begin(), shuffled.begin() + n_test);
  s.train.push_back(s.reference);
  for (int i : others) {
    if (test.count(i)) {
      s.test.push_back(i);
    } else {
      s.train.push_back(i);
    }
  }
  return s;
}

double Rms(const Eigen::VectorXd& r) {
  return r.size() ? std::sqrt(r.squaredNorm() / static_cast<double>(r.size())) : 0.0;
}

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

void Columns(const Eigen::MatrixXd& j, const std::vector<int>& free, Eigen::MatrixXd* out) {
  out->resize(j.rows(), static_cast<Eigen::Index>(free.size()));
  for (size_t i = 0; i < free.size(); ++i) out->col(static_cast<Eigen::Index>(i)) = j.col(free[i]);
}

// Norm of a step with lengths in mm and angles in degrees.
double StepNormInterface(const std::vector<int>& free, const Eigen::VectorXd& step, int n) {
  const int np = kinematics::NumParameters(n);
  double s2 = 0;
  for (size_t i = 0; i < free.size(); ++i) {
    const int c = free[i];
    const bool angle = c < np ? kinematics::ParameterIsAngle(c, n) : (c < np + 3);
    const double v = step[static_cast<Eigen::Index>(i)] * (angle ? kRadToDeg : 1.0);
    s2 += v * v;
  }
  return std::sqrt(s2);
}

// Norm of the free parameter values in internal units (for the relative step test).
double ValueNorm(const State& st, const std::vector<int>& free) {
  const int n = st.robot.num_joints();
  const int np = kinematics::NumParameters(n);
  double s2 = 0;
  for (int c : free) {
    double v = 0;
    if (c < np) {
      v = kinematics::GetParameter(st.robot, c);
      if (kinematics::ParameterIsAngle(c, n)) v /= kRadToDeg;
    } else if (c >= np + 3) {
      v = st.translation[c - np - 3];
    }
    s2 += v * v;
  }
  return std::sqrt(s2);
}

struct FitOutput {
  State state;
  std::vector<IterationRecord> history;
  bool converged = false;
  std::string reason;
  int iterations = 0;
  bool cancelled = false;
};

// Test RMS of reference distances for the history (0 if no test poses).
double TestRms(const State& st, const std::vector<Observation>& obs, const Split& split) {
  if (split.test.empty()) return 0.0;
  return DistanceStats(st.robot, obs, split.reference, split.test).rms_mm;
}

bool Report(const ProgressCallback& progress, FitOutput* out, const IterationRecord& rec) {
  out->history.push_back(rec);
  if (progress && !progress(rec)) {
    out->cancelled = true;
    return false;
  }
  return true;
}

FitOutput FitLm(const Problem& problem, State state, const std::vector<int>& free,
                const CalibrationOptions& opt, const Split& split,
                const ProgressCallback& progress) {
  FitOutput out;
  const RobustLoss loss{opt.loss, opt.loss_scale_mm};
  const int n = state.robot.num_joints();
  const auto& obs = *problem.observations;
  Eigen::VectorXd r;
  Eigen::MatrixXd jfull;
  Evaluate(problem, state, &r, &jfull);
  double cost = loss.Cost(r);
  double lambda = 1e-4;
  double nu = 2.0;
  IterationRecord rec0;
  rec0.iteration = 0;
  rec0.rms_mm = Rms(r);
  rec0.test_rms_mm = TestRms(state, obs, split);
  if (!Report(progress, &out, rec0)) return out;
  Eigen::MatrixXd jw;
  Eigen::VectorXd rw;
  auto weigh = [&]() {
    Columns(jfull, free, &jw);
    rw = r;
    if (opt.loss != Loss::kNone) {
      for (Eigen::Index i = 0; i < r.size(); ++i) {
        const double w = std::sqrt(loss.Weight(r[i] * r[i]));
        rw[i] *= w;
        jw.row(i) *= w;
      }
    }
  };
  weigh();
  for (int it = 1; it <= opt.max_iterations; ++it) {
    out.iterations = it;
    const Eigen::VectorXd g = jw.transpose() * rw;
    if (g.cwiseAbs().maxCoeff() <= opt.gradient_tolerance) {
      out.converged = true;
      out.reason = absl::StrFormat("gradient max-norm %.3g <= gradient_tolerance %.3g",
                                   g.cwiseAbs().maxCoeff(), opt.gradient_tolerance);
      out.iterations = it - 1;
      break;
    }
    const Eigen::MatrixXd a = jw.transpose() * jw;
    Eigen::VectorXd d = a.diagonal().cwiseMax(1e-12 * a.diagonal().maxCoeff());
    Eigen::MatrixXd damped = a;
    damped.diagonal() += lambda * d;
    const Eigen::VectorXd step = damped.ldlt().solve(-g);
    const double xnorm = ValueNorm(state, free);
    if (step.norm() <= opt.parameter_tolerance * (xnorm + opt.parameter_tolerance)) {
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
    const double predicted = -(step.dot(g) + 0.5 * step.dot(a * step));
    IterationRecord rec;
    rec.iteration = it;
    if (std::isfinite(cost_t) && cost_t < cost) {
      const double rho = predicted > 0 ? (cost - cost_t) / predicted : 1.0;
      const double rel = (cost - cost_t) / std::max(cost, 1e-300);
      state = trial;
      cost = cost_t;
      Evaluate(problem, state, &r, &jfull);
      weigh();
      lambda *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3));
      nu = 2.0;
      rec.rms_mm = Rms(r);
      rec.test_rms_mm = TestRms(state, obs, split);
      rec.step_norm = StepNormInterface(free, step, n);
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
      rec.rms_mm = Rms(r);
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

// The paper's method: linearised squared distances, pseudo-inverse steps.
FitOutput FitPaper(const Problem& problem, State state, const std::vector<int>& free,
                   const CalibrationOptions& opt, const Split& split,
                   const ProgressCallback& progress) {
  FitOutput out;
  const auto& obs = *problem.observations;
  const int n = state.robot.num_joints();
  const int k = static_cast<int>(problem.poses.size());
  const int m = static_cast<int>(problem.pair_list.size());
  auto residual_rms = [&](const State& st) {
    Eigen::VectorXd r;
    Evaluate(problem, st, &r, nullptr);
    return Rms(r);
  };
  IterationRecord rec0;
  rec0.rms_mm = residual_rms(state);
  rec0.test_rms_mm = TestRms(state, obs, split);
  if (!Report(progress, &out, rec0)) return out;
  std::vector<Eigen::Vector3d> p(static_cast<size_t>(k));
  std::vector<kinematics::PositionJacobian> jac(static_cast<size_t>(k));
  for (int it = 1; it <= opt.max_iterations; ++it) {
    out.iterations = it;
    for (int i = 0; i < k; ++i) {
      kinematics::ToolPositionAndJacobianUnchecked(
          state.robot,
          obs[static_cast<size_t>(problem.poses[static_cast<size_t>(i)])].joints_deg.data(),
          &p[static_cast<size_t>(i)], &jac[static_cast<size_t>(i)]);
    }
    Eigen::MatrixXd a(m, static_cast<Eigen::Index>(free.size()));
    Eigen::VectorXd b(m);
    for (int r = 0; r < m; ++r) {
      const auto [ia, ib] = problem.pair_list[static_cast<size_t>(r)];
      const Eigen::Vector3d dl = p[static_cast<size_t>(ib)] - p[static_cast<size_t>(ia)];
      const double big_l =
          (obs[static_cast<size_t>(problem.poses[static_cast<size_t>(ib)])].apex_mm -
           obs[static_cast<size_t>(problem.poses[static_cast<size_t>(ia)])].apex_mm)
              .norm();
      // Eq. 13-14: (L^2 - l^2) / 2 = (p_k - p_1)^T (J_k - J_1) dphi
      const Eigen::RowVectorXd row =
          dl.transpose() * (jac[static_cast<size_t>(ib)] - jac[static_cast<size_t>(ia)]);
      for (size_t c = 0; c < free.size(); ++c) a(r, static_cast<Eigen::Index>(c)) = row[free[c]];
      b[r] = 0.5 * (big_l * big_l - dl.squaredNorm());
    }
    // Eq. 16: dphi = A^+ b (column-scaled for conditioning; the scaling does not change the
    // least-squares solution when A has full column rank).
    Eigen::VectorXd scale = a.colwise().norm().transpose().cwiseMax(1e-300);
    const Eigen::MatrixXd as = a * scale.cwiseInverse().asDiagonal();
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(as);
    cod.setThreshold(1e-12);
    const Eigen::VectorXd step = (cod.solve(b).array() / scale.array()).matrix();
    ApplyStep(free, step, &state);
    IterationRecord rec;
    rec.iteration = it;
    rec.rms_mm = residual_rms(state);
    rec.test_rms_mm = TestRms(state, obs, split);
    rec.step_norm = StepNormInterface(free, step, n);
    if (!Report(progress, &out, rec)) return out;
    const double xnorm = ValueNorm(state, free);
    if (!std::isfinite(rec.rms_mm)) {
      out.reason = "the iteration diverged (non-finite residuals)";
      break;
    }
    if (step.norm() <= opt.parameter_tolerance * (xnorm + opt.parameter_tolerance)) {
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

// Standard errors (sandwich with per-pose apex noise; see calibrate.h) in internal units.
// With M = J^T J = D Ms D (D: column norms) and Ms = L L^T:
//   (J^T J)^-1 J^T G = D^-1 L^-T L^-1 D^-1 J^T G,   |Q^T G|^2 = |L^-1 D^-1 J^T G|^2.
Eigen::VectorXd StandardErrors(const Problem& problem, const State& state,
                               const std::vector<int>& free, double* sigma_out) {
  Eigen::VectorXd r;
  Eigen::MatrixXd j;
  Evaluate(problem, state, &r, &j);
  Columns(Eigen::MatrixXd(j), free, &j);
  const Eigen::Index p = j.cols();
  const Eigen::MatrixXd jtj = j.transpose() * j;
  const Eigen::VectorXd d = jtj.diagonal().cwiseMax(1e-300).cwiseSqrt();
  const Eigen::MatrixXd ms = d.cwiseInverse().asDiagonal() * jtj * d.cwiseInverse().asDiagonal();
  const Eigen::MatrixXd jg =
      d.cwiseInverse().asDiagonal() * TransposeTimesMeasurementJacobian(problem, j);
  Eigen::LLT<Eigen::MatrixXd> llt(ms);
  Eigen::MatrixXd x, bs;
  if (llt.info() == Eigen::Success) {
    x = llt.matrixL().solve(jg);
    bs = llt.matrixU().solve(x);
  } else {  // numerically singular: least-squares fallback
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(ms);
    bs = cod.solve(jg);
    x = Eigen::MatrixXd::Zero(p, jg.cols());
    const Eigen::MatrixXd proj = jg.transpose() * bs;  // G^T H G restricted: trace below
    const double tr = proj.trace();
    const double trace = MeasurementJacobianSquaredNorm(problem) - tr;
    const double sigma2 = trace > 0 ? r.squaredNorm() / trace : 0.0;
    *sigma_out = std::sqrt(sigma2);
    Eigen::VectorXd se(p);
    for (Eigen::Index i = 0; i < p; ++i) se[i] = std::sqrt(bs.row(i).squaredNorm() * sigma2) / d[i];
    return se;
  }
  const double trace = MeasurementJacobianSquaredNorm(problem) - x.squaredNorm();
  const double sigma2 = trace > 0 ? r.squaredNorm() / trace : 0.0;
  *sigma_out = std::sqrt(sigma2);
  Eigen::VectorXd se(p);
  for (Eigen::Index i = 0; i < p; ++i) se[i] = std::sqrt(bs.row(i).squaredNorm() * sigma2) / d[i];
  return se;
}

struct FitAll {
  CalibrationResult result;
  bool cancelled = false;
};

absl::StatusOr<FitAll> RunOnce(const kinematics::RobotModel& nominal,
                               const std::vector<Observation>& obs,
                               const CalibrationOptions& options, const Split& split,
                               const ProgressCallback& progress) {
  const int n = nominal.num_joints();
  const int np = kinematics::NumParameters(n);
  if (split.train.size() < 4) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "%d training poses; at least 4 are needed (more than the identifiable parameters: "
        "typically 30 or more)",
        split.train.size()));
  }
  std::vector<bool> pinned, freed;
  if (auto s = ParseParameterLists(options, n, &pinned, &freed); !s.ok()) return s;
  const long long k = static_cast<long long>(split.train.size());
  const long long residuals = options.model == MeasurementModel::kPosition ? 3 * k
                              : options.pairs == PairMode::kAllPairs       ? k * (k - 1) / 2
                                                                           : k - 1;
  if (residuals > options.max_residuals) {
    return absl::ResourceExhaustedError(
        absl::StrFormat("%d training poses give %d residuals (%s), more than max_residuals %d; use "
                        "pairs = reference, fewer poses, or raise max_residuals",
                        k, residuals, PairModeName(options.pairs), options.max_residuals));
  }
  const Problem problem = MakeProblem(obs, split.train, options.pairs, options.model);
  State state;
  state.robot = nominal;
  if (options.model == MeasurementModel::kPosition) InitialTransform(problem, &state);
  IdentifiabilityReport ident;
  const std::vector<int> free =
      SelectParameters(problem, state, pinned, freed, options.identifiability_threshold, &ident);
  int num_model_free = 0;
  for (int c : free) num_model_free += c < np;
  if (num_model_free == 0) {
    return absl::FailedPreconditionError(
        "singular problem: no kinematic parameter is identifiable from these poses (the "
        "Jacobian has no usable column); use more varied poses or free parameters explicitly");
  }
  if (problem.num_residuals() <= static_cast<int>(free.size())) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "too few poses: %d training residuals for %d estimated parameters; add poses (need "
        "more residuals than parameters)",
        problem.num_residuals(), free.size()));
  }

  FitOutput fit = options.method == Method::kPaper
                      ? FitPaper(problem, state, free, options, split, progress)
                      : FitLm(problem, state, free, options, split, progress);
  FitAll all;
  if (fit.cancelled) {
    all.cancelled = true;
    return all;
  }
  CalibrationResult& res = all.result;
  res.robot_name = nominal.name;
  res.method = options.method;
  res.pairs = options.pairs;
  res.model = options.model;
  res.nominal_model = nominal;
  res.calibrated_model = fit.state.robot;
  res.history = std::move(fit.history);
  res.converged = fit.converged;
  res.termination_reason = fit.reason;
  res.iterations = fit.iterations;

  double sigma = 0;
  const Eigen::VectorXd se = StandardErrors(problem, fit.state, free, &sigma);
  std::vector<double> se_by_col(static_cast<size_t>(np), 0.0);
  for (size_t i = 0; i < free.size(); ++i) {
    if (free[i] < np) {
      se_by_col[static_cast<size_t>(free[i])] =
          se[static_cast<Eigen::Index>(i)] *
          (kinematics::ParameterIsAngle(free[i], n) ? kRadToDeg : 1.0);
    }
  }
  for (int c = 0; c < np; ++c) {
    ParameterReport pr;
    pr.name = kinematics::ParameterName(c, n);
    pr.unit = kinematics::ParameterUnit(c, n);
    pr.nominal = kinematics::GetParameter(nominal, c);
    pr.value = kinematics::GetParameter(fit.state.robot, c);
    pr.delta = pr.value - pr.nominal;
    pr.identified = ident.parameters[static_cast<size_t>(c)].identifiable;
    pr.pinned = pinned[static_cast<size_t>(c)];
    pr.freed = freed[static_cast<size_t>(c)];
    pr.std_error = se_by_col[static_cast<size_t>(c)];
    pr.fixed_reason = ident.parameters[static_cast<size_t>(c)].reason;
    res.parameters.push_back(pr);
  }
  res.stats.train_before = DistanceStats(nominal, obs, split.reference, split.train);
  res.stats.train_after = DistanceStats(fit.state.robot, obs, split.reference, split.train);
  res.stats.test_before = DistanceStats(nominal, obs, split.reference, split.test);
  res.stats.test_after = DistanceStats(fit.state.robot, obs, split.reference, split.test);

  Diagnostics& d = res.diagnostics;
  d.num_poses = static_cast<int>(obs.size());
  d.num_train_poses = static_cast<int>(split.train.size());
  d.num_test_poses = static_cast<int>(split.test.size());
  d.num_residuals = problem.num_residuals();
  d.num_parameters = np;
  d.num_identified = num_model_free;
  d.rank = ident.rank;
  d.condition_number = ident.condition_number;
  d.observability_index = ident.observability_index;
  d.noise_sigma_mm = sigma;
  d.reference_pose_id = obs[static_cast<size_t>(split.reference)].pose_id;
  for (int i : split.train) d.train_pose_ids.push_back(obs[static_cast<size_t>(i)].pose_id);
  for (int i : split.test) d.test_pose_ids.push_back(obs[static_cast<size_t>(i)].pose_id);
  if (options.model == MeasurementModel::kPosition) {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = fit.state.rotation;
    t.translation() = fit.state.translation;
    d.scanner_from_base = t;
  }
  return all;
}

}  // namespace
}  // namespace internal

absl::StatusOr<CalibrationResult> Calibrate(const kinematics::RobotModel& nominal,
                                            const std::vector<Observation>& observations,
                                            const CalibrationOptions& options,
                                            const ProgressCallback& progress) {
  if (auto s = internal::ValidateInput(nominal, observations, options); !s.ok()) return s;
  auto split = internal::MakeSplit(observations, options.split);
  if (!split.ok()) return split.status();
  auto main = internal::RunOnce(nominal, observations, options, *split, progress);
  if (!main.ok()) return main.status();
  if (main->cancelled) return absl::CancelledError("calibration cancelled by the caller");
  CalibrationResult result = std::move(main->result);

  if (options.k_folds >= 2) {
    std::vector<int> others;
    for (int i = 0; i < static_cast<int>(observations.size()); ++i) {
      if (i != split->reference) others.push_back(i);
    }
    if (options.k_folds > static_cast<int>(others.size())) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "k_folds %d exceeds the %d non-reference poses", options.k_folds, others.size()));
    }
    std::mt19937_64 rng(options.split.seed ^ 0x9e3779b97f4a7c15ULL);
    std::shuffle(others.begin(), others.end(), rng);
    KFoldStats kf;
    kf.k = options.k_folds;
    std::vector<double> rms_after;
    for (int f = 0; f < options.k_folds; ++f) {
      internal::Split s;
      s.reference = split->reference;
      s.train.push_back(s.reference);
      for (size_t i = 0; i < others.size(); ++i) {
        if (static_cast<int>(i % static_cast<size_t>(options.k_folds)) == f) {
          s.test.push_back(others[i]);
        } else {
          s.train.push_back(others[i]);
        }
      }
      std::sort(s.test.begin(), s.test.end());
      std::sort(s.train.begin() + 1, s.train.end());
      ProgressCallback fold_progress;
      if (progress) {
        fold_progress = [&progress, f](const IterationRecord& rec) {
          IterationRecord in_fold = rec;
          in_fold.fold = f + 1;
          return progress(in_fold);
        };
      }
      auto fold = internal::RunOnce(nominal, observations, options, s, fold_progress);
      if (!fold.ok()) {
        return absl::Status(fold.status().code(),
                            absl::StrCat("k-fold fold ", f + 1, ": ", fold.status().message()));
      }
      if (fold->cancelled) {
        return absl::CancelledError(
            absl::StrCat("calibration cancelled by the caller in k-fold "
                         "fold ",
                         f + 1, " of ", options.k_folds));
      }
      FoldResult fr;
      fr.test_pose_ids = fold->result.diagnostics.test_pose_ids;
      fr.test_before = fold->result.stats.test_before;
      fr.test_after = fold->result.stats.test_after;
      fr.converged = fold->result.converged;
      kf.mean_test_rms_before_mm += fr.test_before.rms_mm / options.k_folds;
      kf.mean_test_rms_after_mm += fr.test_after.rms_mm / options.k_folds;
      rms_after.push_back(fr.test_after.rms_mm);
      kf.folds.push_back(std::move(fr));
    }
    double var = 0;
    for (double v : rms_after)
      var += (v - kf.mean_test_rms_after_mm) * (v - kf.mean_test_rms_after_mm);
    kf.std_test_rms_after_mm =
        rms_after.size() > 1 ? std::sqrt(var / static_cast<double>(rms_after.size() - 1)) : 0.0;
    result.kfold = std::move(kf);
  }
  return result;
}

absl::StatusOr<ErrorStats> EvaluateDistanceErrors(const kinematics::RobotModel& model,
                                                  const std::vector<Observation>& observations,
                                                  const std::string& reference_pose_id) {
  CalibrationOptions relaxed;
  relaxed.check_joint_limits = false;
  relaxed.min_pose_separation_deg = 0;
  if (auto s = internal::ValidateInput(model, observations, relaxed); !s.ok()) return s;
  if (observations.empty()) return absl::InvalidArgumentError("no observations");
  int ref = 0;
  if (!reference_pose_id.empty()) {
    ref = -1;
    for (size_t i = 0; i < observations.size(); ++i) {
      if (observations[i].pose_id == reference_pose_id) ref = static_cast<int>(i);
    }
    if (ref < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("unknown reference pose id '", reference_pose_id, "'"));
    }
  }
  std::vector<int> all(observations.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  return internal::DistanceStats(model, observations, ref, all);
}

}  // namespace calib::calibration
