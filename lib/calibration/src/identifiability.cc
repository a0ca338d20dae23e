// Identifiability: column-scaled greedy pivoted QR (Gram-Schmidt) of the stacked Jacobian
// at nominal, with a reason for every fixed parameter.
#include "calib/calibration/identifiability.h"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/status_macros.h"
#include "select.h"
#include "validate.h"

namespace calib::calibration {
namespace internal {

namespace {

// Model columns (np of them: the model's parameters, then the markers') and the transform's.
std::string ColumnName(int c, int num_links, int np) {
  return c < np ? ModelColumnName(c, num_links) : kTransformNames[c - np];
}

// Preference among exactly dependent columns (higher wins; then the later index).
int TieRank(int c, int num_links) {
  if (c >= kinematics::NumParameters(num_links)) return 0;  // a marker's offset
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

// Greedy pivoted Gram-Schmidt (with re-orthogonalisation) of the scaled columns j: q holds
// the orthonormal basis, rmat the R factor (scaled chosen columns = q rmat), w the working
// columns deflated as columns are chosen.
struct GreedyQr {
  explicit GreedyQr(const Eigen::MatrixXd& scaled)
      : j(scaled),
        w(scaled),
        q(scaled.rows(), scaled.cols()),
        rmat(Eigen::MatrixXd::Zero(scaled.cols(), scaled.cols())),
        diag(static_cast<size_t>(scaled.cols()), 0.0),
        used(static_cast<size_t>(scaled.cols()), false) {}

  void Take(int c) {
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
      for (int o = 0; o < static_cast<int>(j.cols()); ++o) {
        if (!used[static_cast<size_t>(o)]) w.col(o) -= q.col(nq) * q.col(nq).dot(w.col(o));
      }
      ++nq;
    }
  }

  const Eigen::MatrixXd& j;
  Eigen::MatrixXd w;
  Eigen::MatrixXd q;
  Eigen::MatrixXd rmat;
  std::vector<double> diag;
  std::vector<bool> used;
  std::vector<int> chosen;
  int nq = 0;
};

// "dependent on d4 (0.5), d2 (-1): ..." for the unchosen column c.
std::string DependenceReason(const GreedyQr& qr,
                             const Eigen::ColPivHouseholderQR<Eigen::MatrixXd>& rqr, int c, int n,
                             int np, double threshold) {
  const int nk = static_cast<int>(qr.chosen.size());
  // Its scaled column ~ (chosen scaled columns) coef: q rmat coef = q q^T col.
  const Eigen::VectorXd coef = rqr.solve(qr.q.leftCols(qr.nq).transpose() * qr.j.col(c));
  const double resid = qr.w.col(c).norm();
  std::vector<int> order(static_cast<size_t>(nk));
  for (int i = 0; i < nk; ++i) order[static_cast<size_t>(i)] = i;
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return std::abs(coef[a]) > std::abs(coef[b]); });
  std::string names;
  const double top = std::abs(coef[order[0]]);
  for (size_t i = 0; i < order.size() && i < 4; ++i) {
    if (std::abs(coef[order[i]]) < 0.05 * top) break;
    absl::StrAppend(&names, names.empty() ? "" : ", ",
                    ColumnName(qr.chosen[static_cast<size_t>(order[i])], n, np),
                    absl::StrFormat(" (%.2g)", coef[order[i]]));
  }
  return absl::StrFormat("dependent on %s: the rest of its scaled column is %.1e < threshold %.1e",
                         names, resid, threshold);
}

// Condition number and observability index of the scaled identifiable model columns:
// their singular values are those of the matching columns of the R factor.
void Conditioning(const GreedyQr& qr, int np, int m, IdentifiabilityReport* report) {
  if (report->rank == 0 || qr.nq == 0) return;
  Eigen::MatrixXd a(qr.nq, report->rank);
  int col = 0;
  for (int k = 0; k < static_cast<int>(qr.chosen.size()); ++k) {
    if (qr.chosen[static_cast<size_t>(k)] < np) a.col(col++) = qr.rmat.col(k).head(qr.nq);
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

void FillReport(const GreedyQr& qr, const std::vector<bool>& zero, const std::vector<bool>& pinned,
                int n, int np, double threshold, const char* what, IdentifiabilityReport* report) {
  const int nk = static_cast<int>(qr.chosen.size());
  report->parameters.assign(static_cast<size_t>(np), {});
  report->identifiable_indices.clear();
  report->num_residuals = static_cast<int>(qr.j.rows());
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> rqr;
  if (nk > 0 && qr.nq > 0) rqr.compute(qr.rmat.topLeftCorner(qr.nq, nk));
  for (int c = 0; c < np; ++c) {
    const size_t uc = static_cast<size_t>(c);
    ParameterIdentifiability& pi = report->parameters[uc];
    pi.name = ModelColumnName(c, n);
    pi.relative_diagonal = qr.used[uc] ? qr.diag[uc] : qr.w.col(c).norm();
    if (qr.used[uc]) {
      pi.identifiable = true;
      report->identifiable_indices.push_back(c);
    } else if (pinned[uc]) {
      pi.reason = "pinned by user";
    } else if (zero[uc]) {
      pi.relative_diagonal = 0;
      pi.reason = absl::StrCat("zero column: no effect on ", what);
    } else if (nk == 0 || qr.nq == 0) {
      pi.reason = "not identifiable: no parameter was chosen";
    } else {
      pi.reason = DependenceReason(qr, rqr, c, n, np, threshold);
    }
  }
  report->rank = static_cast<int>(report->identifiable_indices.size());
  Conditioning(qr, np, report->num_residuals, report);
}

}  // namespace

std::vector<int> SelectColumns(Eigen::MatrixXd j, int n, int np, const std::vector<bool>& pinned,
                               const std::vector<bool>& freed, double threshold, const char* what,
                               IdentifiabilityReport* report) {
  const int nc = static_cast<int>(j.cols());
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
  // Forced columns first (transform, then user-freed), then the largest remaining residual
  // norm while it is at least the threshold.
  GreedyQr qr(j);
  for (int c = np; c < nc; ++c) qr.Take(c);
  for (int c = 0; c < np; ++c) {
    if (freed[static_cast<size_t>(c)] && !pinned[static_cast<size_t>(c)]) qr.Take(c);
  }
  auto candidate = [&](int c) {
    const size_t uc = static_cast<size_t>(c);
    return !qr.used[uc] && !zero[uc] && !pinned[uc];
  };
  while (true) {
    double max_norm_left = 0;
    for (int c = 0; c < np; ++c) {
      if (candidate(c)) max_norm_left = std::max(max_norm_left, qr.w.col(c).norm());
    }
    // Exact ties are dependent columns (d2, d3, d4 of parallel axes; theta4 and beta4;
    // d6 and tool_z...): prefer the classical D-H parameter (theta, alpha, a, d) over beta
    // and the tool offset, then the later link, as the paper does.
    int best = -1;
    double best_norm = 0;
    for (int c = 0; c < np; ++c) {
      if (!candidate(c)) continue;
      const double nv = qr.w.col(c).norm();
      if (nv < max_norm_left * (1 - 1e-9)) continue;
      if (best < 0 || TieRank(c, n) >= TieRank(best, n)) {
        best = c;
        best_norm = nv;
      }
    }
    if (best < 0 || best_norm < threshold) break;
    qr.Take(best);
  }

  std::vector<int> free;
  for (int c = 0; c < np; ++c) {
    if (qr.used[static_cast<size_t>(c)]) free.push_back(c);
  }
  for (int c = np; c < nc; ++c) free.push_back(c);
  if (report != nullptr) FillReport(qr, zero, pinned, n, np, threshold, what, report);
  return free;
}

std::vector<int> SelectParameters(const Problem& problem, const State& state,
                                  const std::vector<bool>& pinned, const std::vector<bool>& freed,
                                  double threshold, IdentifiabilityReport* report) {
  Eigen::VectorXd r;
  Eigen::MatrixXd j;
  Evaluate(problem, state, &r, &j);
  const char* what = problem.model == MeasurementModel::kDistance   ? "distances"
                     : problem.model == MeasurementModel::kPosition ? "positions"
                                                                    : "poses";
  const int n = state.robot.num_joints();
  return SelectColumns(std::move(j), n, problem.num_model_columns(n), pinned, freed, threshold,
                       what, report);
}

}  // namespace internal

absl::StatusOr<IdentifiabilityReport> AnalyzeIdentifiability(
    const kinematics::RobotModel& nominal, const std::vector<Observation>& observations,
    const CalibrationOptions& options) {
  RETURN_IF_ERROR(internal::ValidateInput(nominal, observations, options));
  std::vector<bool> pinned, freed;
  RETURN_IF_ERROR(internal::ParseParameterLists(options, nominal.num_joints(), &pinned, &freed));
  RETURN_IF_ERROR(
      internal::CheckResidualLimit(static_cast<long long>(observations.size()), options));
  std::vector<int> poses(observations.size());
  for (size_t i = 0; i < poses.size(); ++i) poses[i] = static_cast<int>(i);
  const internal::Problem problem = internal::MakeProblem(
      observations, poses, options.pairs, options.model, options.orientation_weight_mm_per_deg,
      static_cast<int>(options.marker_offsets_mm.size()));
  internal::State state = internal::InitialState(nominal, options);
  if (options.model != MeasurementModel::kDistance) internal::InitialTransform(problem, &state);
  IdentifiabilityReport report;
  internal::SelectParameters(problem, state, pinned, freed, options.identifiability_threshold,
                             &report);
  return report;
}

}  // namespace calib::calibration
