// Calibrate(): validation, split, identifiability, the fit (fit.h), and the result tables.
#include "calib/calibration/calibrate.h"

#include <algorithm>
#include <set>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/status_macros.h"
#include "calib/base/units.h"
#include "fit.h"
#include "problem.h"
#include "select.h"
#include "split.h"
#include "statistics.h"
#include "validate.h"

namespace calib::calibration {
namespace internal {
namespace {

struct FitAll {
  CalibrationResult result;
  bool cancelled = false;
};

// Per-parameter rows: nominal, value, std error (interface units), identifiability; the
// model's parameters, then the extra markers' offsets.
std::vector<ParameterReport> ParameterRows(const State& nominal, const State& fitted,
                                           const std::vector<int>& free, const Eigen::VectorXd& se,
                                           const IdentifiabilityReport& ident,
                                           const std::vector<bool>& pinned,
                                           const std::vector<bool>& freed) {
  const int n = nominal.robot.num_joints();
  const int np = kinematics::NumParameters(n) + 3 * static_cast<int>(nominal.marker_offsets.size());
  std::vector<double> se_by_col(static_cast<size_t>(np), 0.0);
  for (size_t i = 0; i < free.size(); ++i) {
    if (free[i] < np) {
      se_by_col[static_cast<size_t>(free[i])] =
          se[static_cast<Eigen::Index>(i)] * (ModelColumnIsAngle(free[i], n) ? kRadToDeg : 1.0);
    }
  }
  std::vector<ParameterReport> rows;
  for (int c = 0; c < np; ++c) {
    const size_t uc = static_cast<size_t>(c);
    ParameterReport pr;
    pr.name = ModelColumnName(c, n);
    pr.unit = ModelColumnUnit(c, n);
    pr.nominal = ModelColumnValue(nominal, c);
    pr.value = ModelColumnValue(fitted, c);
    pr.delta = pr.value - pr.nominal;
    pr.identified = ident.parameters[uc].identifiable;
    pr.pinned = pinned[uc];
    pr.freed = freed[uc];
    pr.std_error = se_by_col[uc];
    pr.fixed_reason = ident.parameters[uc].reason;
    rows.push_back(pr);
  }
  return rows;
}

// The rows and columns of `correlation` (over `free`) that are model columns (np of them).
ParameterCorrelation IdentifiedCorrelation(const std::vector<int>& free, int n, int np,
                                           const Eigen::MatrixXd& correlation) {
  std::vector<Eigen::Index> rows;
  ParameterCorrelation out;
  for (size_t i = 0; i < free.size(); ++i) {
    if (free[i] >= np) continue;
    rows.push_back(static_cast<Eigen::Index>(i));
    out.names.push_back(ModelColumnName(free[i], n));
  }
  const Eigen::Index k = static_cast<Eigen::Index>(rows.size());
  out.rho.resize(k, k);
  for (Eigen::Index a = 0; a < k; ++a) {
    for (Eigen::Index b = 0; b < k; ++b) out.rho(a, b) = correlation(rows[a], rows[b]);
  }
  return out;
}

// The pose ids of `indices` (observations), each once, in order (a pose with several
// markers has several observations).
std::vector<std::int32_t> PoseIds(const std::vector<Observation>& obs,
                                  const std::vector<int>& indices) {
  std::vector<std::int32_t> ids;
  std::set<std::int32_t> seen;
  for (int i : indices) {
    const std::int32_t id = obs[static_cast<size_t>(i)].pose_id;
    if (seen.insert(id).second) ids.push_back(id);
  }
  return ids;
}

void FillDiagnostics(const std::vector<Observation>& obs, const Split& split,
                     const Problem& problem, const IdentifiabilityReport& ident, int np,
                     int num_model_free, double sigma, const State& fitted, Diagnostics* d) {
  d->train_pose_ids = PoseIds(obs, split.train);
  d->test_pose_ids = PoseIds(obs, split.test);
  std::set<std::int32_t> poses;
  for (const Observation& o : obs) poses.insert(o.pose_id);
  d->num_poses = static_cast<int>(poses.size());
  d->num_train_poses = static_cast<int>(d->train_pose_ids.size());
  d->num_test_poses = static_cast<int>(d->test_pose_ids.size());
  d->num_residuals = problem.num_residuals();
  d->num_parameters = np;
  d->num_identified = num_model_free;
  d->rank = ident.rank;
  d->condition_number = ident.condition_number;
  d->observability_index = ident.observability_index;
  d->noise_sigma_mm = sigma;
  d->reference_pose_id = obs[static_cast<size_t>(split.reference)].pose_id;
  if (problem.model != MeasurementModel::kDistance) {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = fitted.rotation;
    t.translation() = fitted.translation;
    d->scanner_from_base = t;
  }
  if (problem.model == MeasurementModel::kPose) d->flange_to_jig = fitted.jig_rotation;
}

absl::StatusOr<FitAll> RunOnce(const kinematics::RobotModel& nominal,
                               const std::vector<Observation>& obs,
                               const CalibrationOptions& options, const Split& split,
                               const ProgressCallback& progress) {
  const int n = nominal.num_joints();
  if (split.train.size() < 4) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "%d training poses; at least 4 are needed (more than the identifiable parameters: "
        "typically 30 or more)",
        split.train.size()));
  }
  std::vector<bool> pinned, freed;
  RETURN_IF_ERROR(ParseParameterLists(options, n, &pinned, &freed));
  RETURN_IF_ERROR(CheckResidualLimit(static_cast<long long>(split.train.size()), options));
  const Problem problem = MakeProblem(obs, split.train, options.pairs, options.model,
                                      options.orientation_weight_mm_per_deg,
                                      static_cast<int>(options.marker_offsets_mm.size()));
  const int np = problem.num_model_columns(n);
  const State nominal_state = InitialState(nominal, options);
  State state = nominal_state;
  if (options.model != MeasurementModel::kDistance) InitialTransform(problem, &state);
  IdentifiabilityReport ident;
  const std::vector<int> free =
      SelectParameters(problem, state, pinned, freed, options.identifiability_threshold, &ident);
  const int num_model_free =
      static_cast<int>(std::count_if(free.begin(), free.end(), [np](int c) { return c < np; }));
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
  // All-pairs distances are many more residuals than independent values: the fit must
  // still leave some redundancy, or it is exact and its standard errors are 0 / 0.
  const int num_free = static_cast<int>(free.size());
  if (const int independent = IndependentMeasurements(problem, num_free); independent <= num_free) {
    const int k = static_cast<int>(problem.poses.size());
    return absl::FailedPreconditionError(absl::StrFormat(
        "too few poses: the %d distances between the %d training points carry only %d "
        "independent values (the shape of %d points up to a rigid motion: at most 3 x %d - 6 "
        "= %d), no more than the %d parameters they identify, so the fit would reproduce them "
        "exactly, with nothing left to estimate the noise and the standard errors or to check "
        "the model; add poses (30 or more are typical)",
        problem.num_residuals(), k, independent, k, k, 3 * k - 6, num_free));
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
  const ParameterCovariance cov = Covariance(problem, fit.state, free, &sigma);
  res.parameters =
      ParameterRows(nominal_state, fit.state, free, cov.std_errors, ident, pinned, freed);
  res.parameter_correlation = IdentifiedCorrelation(free, n, np, cov.correlation);
  const std::vector<Eigen::Vector3d>& nominal_markers = nominal_state.marker_offsets;
  const std::vector<Eigen::Vector3d>& fitted_markers = fit.state.marker_offsets;
  res.stats.train_before =
      DistanceStats(nominal, nominal_markers, obs, split.reference, split.train);
  res.stats.train_after =
      DistanceStats(fit.state.robot, fitted_markers, obs, split.reference, split.train);
  res.stats.test_before = DistanceStats(nominal, nominal_markers, obs, split.reference, split.test);
  res.stats.test_after =
      DistanceStats(fit.state.robot, fitted_markers, obs, split.reference, split.test);
  FillDiagnostics(obs, split, problem, ident, np, num_model_free, sigma, fit.state,
                  &res.diagnostics);
  return all;
}

absl::StatusOr<KFoldStats> KFold(const kinematics::RobotModel& nominal,
                                 const std::vector<Observation>& observations,
                                 const CalibrationOptions& options, int reference,
                                 const ProgressCallback& progress) {
  ASSIGN_OR_RETURN(const std::vector<Split> splits,
                   KFoldSplits(observations, reference, options.k_folds, options.split.seed));
  KFoldStats kf;
  kf.k = options.k_folds;
  for (size_t f = 0; f < splits.size(); ++f) {
    // The caller sees every fold's iterations too (record.fold = f + 1) and may stop there.
    ProgressCallback fold_progress;
    if (progress) {
      fold_progress = [&progress, f](const IterationRecord& rec) {
        IterationRecord in_fold = rec;
        in_fold.fold = static_cast<int>(f) + 1;
        return progress(in_fold);
      };
    }
    absl::StatusOr<FitAll> fold = RunOnce(nominal, observations, options, splits[f], fold_progress);
    if (!fold.ok()) {
      return absl::Status(fold.status().code(),
                          absl::StrCat("k-fold fold ", f + 1, ": ", fold.status().message()));
    }
    if (fold->cancelled) {
      return absl::CancelledError(absl::StrCat(
          "calibration cancelled by the caller in k-fold fold ", f + 1, " of ", options.k_folds));
    }
    FoldResult fr;
    fr.test_pose_ids = fold->result.diagnostics.test_pose_ids;
    fr.test_before = fold->result.stats.test_before;
    fr.test_after = fold->result.stats.test_after;
    fr.converged = fold->result.converged;
    kf.folds.push_back(std::move(fr));
  }
  SummariseFolds(&kf);
  return kf;
}

}  // namespace
}  // namespace internal

absl::StatusOr<CalibrationResult> Calibrate(const kinematics::RobotModel& nominal,
                                            const std::vector<Observation>& observations,
                                            const CalibrationOptions& options,
                                            const ProgressCallback& progress) {
  RETURN_IF_ERROR(internal::ValidateInput(nominal, observations, options));
  ASSIGN_OR_RETURN(const internal::Split split, internal::MakeSplit(observations, options.split));
  ASSIGN_OR_RETURN(internal::FitAll main,
                   internal::RunOnce(nominal, observations, options, split, progress));
  if (main.cancelled) return absl::CancelledError("calibration cancelled by the caller");
  CalibrationResult result = std::move(main.result);
  if (options.k_folds >= 2) {
    ASSIGN_OR_RETURN(result.kfold,
                     internal::KFold(nominal, observations, options, split.reference, progress));
  }
  return result;
}

absl::StatusOr<ErrorStats> EvaluateDistanceErrors(const kinematics::RobotModel& model,
                                                  const std::vector<Observation>& observations,
                                                  std::optional<std::int32_t> reference_pose_id) {
  CalibrationOptions relaxed;
  relaxed.check_joint_limits = false;
  relaxed.min_pose_separation_deg = 0;
  RETURN_IF_ERROR(internal::ValidateInput(model, observations, relaxed));
  if (observations.empty()) return absl::InvalidArgumentError("no observations");
  int ref = 0;
  if (reference_pose_id.has_value()) {
    auto it = std::find_if(observations.begin(), observations.end(),
                           [&](const Observation& o) { return o.pose_id == *reference_pose_id; });
    if (it == observations.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat("unknown reference pose id ", *reference_pose_id));
    }
    ref = static_cast<int>(it - observations.begin());
  }
  std::vector<int> all(observations.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  return internal::DistanceStats(model, {}, observations, ref, all);
}

}  // namespace calib::calibration
