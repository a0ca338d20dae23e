#include "calib/calibration/identifiability.h"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "problem.h"

namespace calib::calibration {
namespace internal {

namespace {

std::string ColumnName(int c, int num_links) {
  const int np = kinematics::NumParameters(num_links);
  return c < np ? kinematics::ParameterName(c, num_links) : kTransformNames[c - np];
}

// Preference among exactly dependent columns (higher wins; then the later index).
int TieRank(int c, int num_links) {
  switch (kinematics::KindOfParameter(c, num_links)) {
    case kinematics::ParameterKind::kTheta:
      return 50;
    case kinematics::ParameterKind::kAlpha:
      return 40;
    case kinematics::ParameterKind::kA:
      return 30;
    case kinematics::ParameterKind::kD:
      return 20;
    case kinematics::ParameterKind::kBeta:
      return 10;
    default:
      return 0;
  }
}

}  // namespace

std::vector<int> SelectParameters(const Problem& problem, const State& state,
                                  const std::vector<bool>& pinned, const std::vector<bool>& freed,
                                  double threshold, IdentifiabilityReport* report) {
  const int n = state.robot.num_joints();
  const int np = kinematics::NumParameters(n);
  const int nc = problem.num_columns(n);
  Eigen::VectorXd r;
  Eigen::MatrixXd j;
  Evaluate(problem, state, &r, &j);
  const int m = static_cast<int>(j.rows());

  // Column scaling: j becomes the scaled Jacobian (unit columns; zero columns stay zero).
  const Eigen::VectorXd norms = j.colwise().norm().transpose();
  const double zero_tol = 1e-10 * std::max(norms.maxCoeff(), 1e-300);
  std::vector<bool> zero(static_cast<size_t>(nc), false);
  for (int c = 0; c < nc; ++c) {
    if (norms[c] <= zero_tol) {
      zero[static_cast<size_t>(c)] = true;
      j.col(c).setZero();
    } else {
      j.col(c) /= norms[c];
    }
  }
  Eigen::MatrixXd w = j;  // working columns, deflated as columns are chosen

  // Greedy pivoted Gram-Schmidt (with re-orthogonalisation): forced columns first
  // (transform, then user-freed), then the largest remaining residual norm. q holds the
  // orthonormal basis, rmat the R factor (scaled chosen columns = q rmat).
  std::vector<int> chosen;
  std::vector<double> diag(static_cast<size_t>(nc), 0.0);
  std::vector<bool> used(static_cast<size_t>(nc), false);
  Eigen::MatrixXd q(m, nc);
  Eigen::MatrixXd rmat = Eigen::MatrixXd::Zero(nc, nc);
  int nq = 0;
  auto take = [&](int c) {
    const int k = static_cast<int>(chosen.size());
    Eigen::VectorXd v = w.col(c);
    if (nq > 0) v -= q.leftCols(nq) * (q.leftCols(nq).transpose() * v);  // re-orthogonalise
    const double nv = v.norm();
    diag[static_cast<size_t>(c)] = nv;
    used[static_cast<size_t>(c)] = true;
    chosen.push_back(c);
    if (nq > 0) rmat.col(k).head(nq) = q.leftCols(nq).transpose() * j.col(c);
    if (nv > 1e-14) {
      q.col(nq) = v / nv;
      rmat(nq, k) = q.col(nq).dot(j.col(c));
      for (int o = 0; o < nc; ++o) {
        if (!used[static_cast<size_t>(o)]) w.col(o) -= q.col(nq) * q.col(nq).dot(w.col(o));
      }
      ++nq;
    }
  };
  for (int c = np; c < nc; ++c) take(c);
  for (int c = 0; c < np; ++c) {
    if (freed[static_cast<size_t>(c)] && !pinned[static_cast<size_t>(c)]) take(c);
  }
  while (true) {
    double max_norm_left = 0;
    for (int c = 0; c < np; ++c) {
      if (used[static_cast<size_t>(c)] || zero[static_cast<size_t>(c)] ||
          pinned[static_cast<size_t>(c)])
        continue;
      max_norm_left = std::max(max_norm_left, w.col(c).norm());
    }
    // Exact ties are dependent columns (d2, d3, d4 of parallel axes; theta4 and beta4;
    // d6 and tool_z...): prefer the classical D-H parameter (theta, alpha, a, d) over beta
    // and the tool offset, then the later link, as the paper does.
    int best = -1;
    double best_norm = 0;
    for (int c = 0; c < np; ++c) {
      if (used[static_cast<size_t>(c)] || zero[static_cast<size_t>(c)] ||
          pinned[static_cast<size_t>(c)])
        continue;
      const double nv = w.col(c).norm();
      if (nv < max_norm_left * (1 - 1e-9)) continue;
      if (best < 0 || TieRank(c, n) >= TieRank(best, n)) {
        best = c;
        best_norm = nv;
      }
    }
    if (best < 0 || best_norm < threshold) break;
    take(best);
  }

  std::vector<int> free;
  for (int c = 0; c < np; ++c) {
    if (used[static_cast<size_t>(c)]) free.push_back(c);
  }
  for (int c = np; c < nc; ++c) free.push_back(c);

  if (report != nullptr) {
    report->parameters.assign(static_cast<size_t>(np), {});
    report->identifiable_indices.clear();
    report->num_residuals = m;
    const int nk = static_cast<int>(chosen.size());
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> rqr;
    if (nk > 0 && nq > 0) rqr.compute(rmat.topLeftCorner(nq, nk));
    const char* what = problem.model == MeasurementModel::kDistance ? "distances" : "positions";
    for (int c = 0; c < np; ++c) {
      ParameterIdentifiability& pi = report->parameters[static_cast<size_t>(c)];
      pi.name = kinematics::ParameterName(c, n);
      pi.relative_diagonal =
          used[static_cast<size_t>(c)] ? diag[static_cast<size_t>(c)] : w.col(c).norm();
      if (used[static_cast<size_t>(c)]) {
        pi.identifiable = true;
        report->identifiable_indices.push_back(c);
        continue;
      }
      if (pinned[static_cast<size_t>(c)]) {
        pi.reason = "pinned by user";
      } else if (zero[static_cast<size_t>(c)]) {
        pi.relative_diagonal = 0;
        pi.reason = absl::StrCat("zero column: no effect on ", what);
      } else if (nk == 0 || nq == 0) {
        pi.reason = "not identifiable: no parameter was chosen";
      } else {
        // Its scaled column ~ (chosen scaled columns) coef: q rmat coef = q q^T col.
        const Eigen::VectorXd coef = rqr.solve(q.leftCols(nq).transpose() * j.col(c));
        const double resid = w.col(c).norm();
        std::vector<int> order(static_cast<size_t>(nk));
        for (int i = 0; i < nk; ++i) order[static_cast<size_t>(i)] = i;
        std::sort(order.begin(), order.end(),
                  [&](int a, int b) { return std::abs(coef[a]) > std::abs(coef[b]); });
        std::string names;
        const double top = std::abs(coef[order[0]]);
        for (size_t i = 0; i < order.size() && i < 4; ++i) {
          if (std::abs(coef[order[i]]) < 0.05 * top) break;
          absl::StrAppend(&names, names.empty() ? "" : ", ",
                          ColumnName(chosen[static_cast<size_t>(order[i])], n),
                          absl::StrFormat(" (%.2g)", coef[order[i]]));
        }
        pi.reason = absl::StrFormat(
            "dependent on %s: the rest of its scaled column is %.1e < threshold %.1e", names, resid,
            threshold);
      }
    }
    report->rank = static_cast<int>(report->identifiable_indices.size());
    // Condition number and observability index of the scaled identifiable model columns:
    // their singular values are those of the matching columns of the R factor.
    if (report->rank > 0 && nq > 0) {
      Eigen::MatrixXd a(nq, report->rank);
      int col = 0;
      for (int k = 0; k < nk; ++k) {
        if (chosen[static_cast<size_t>(k)] < np) a.col(col++) = rmat.col(k).head(nq);
      }
      Eigen::JacobiSVD<Eigen::MatrixXd> svd(a.leftCols(col));
      const Eigen::VectorXd sv = svd.singularValues();
      const double smin = sv[sv.size() - 1];
      report->condition_number = smin > 0 ? sv[0] / smin : std::numeric_limits<double>::infinity();
      double log_sum = 0;
      for (Eigen::Index i = 0; i < sv.size(); ++i) log_sum += std::log(std::max(sv[i], 1e-300));
      report->observability_index =
          std::exp(log_sum / static_cast<double>(sv.size())) / std::sqrt(static_cast<double>(m));
    }
  }
  return free;
}

}  // namespace internal

absl::StatusOr<IdentifiabilityReport> AnalyzeIdentifiability(
    const kinematics::RobotModel& nominal, const std::vector<Observation>& observations,
    const CalibrationOptions& options) {
  if (auto s = internal::ValidateInput(nominal, observations, options); !s.ok()) return s;
  std::vector<bool> pinned, freed;
  if (auto s = internal::ParseParameterLists(options, nominal.num_joints(), &pinned, &freed);
      !s.ok()) {
    return s;
  }
  const long long k = static_cast<long long>(observations.size());
  const long long residuals = options.model == MeasurementModel::kPosition ? 3 * k
                              : options.pairs == PairMode::kAllPairs       ? k * (k - 1) / 2
                                                                           : k - 1;
  if (residuals > options.max_residuals) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "%d poses give %d residuals, more than max_residuals %d; use pairs = reference, "
        "fewer poses, or raise max_residuals",
        k, residuals, options.max_residuals));
  }
  std::vector<int> poses(observations.size());
  for (size_t i = 0; i < poses.size(); ++i) poses[i] = static_cast<int>(i);
  internal::Problem problem =
      internal::MakeProblem(observations, poses, options.pairs, options.model);
  internal::State state;
  state.robot = nominal;
  if (options.model == MeasurementModel::kPosition) internal::InitialTransform(problem, &state);
  IdentifiabilityReport report;
  internal::SelectParameters(problem, state, pinned, freed, options.identifiability_threshold,
                             &report);
  return report;
}

}  // namespace calib::calibration
