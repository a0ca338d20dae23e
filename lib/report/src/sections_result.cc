// Sections from the CalibrationResult alone: summary + verdict, parameters, iterations,
// k-fold.
#include <cmath>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "calib/v1/robot.pb.h"
#include "calib/v1/session.pb.h"
#include "html.h"
#include "sections.h"
#include "vega_specs.h"

namespace calib::report::internal {
namespace {

void AddStatsRow(Table& t, const char* set, const calib::v1::ErrorStats& before,
                 const calib::v1::ErrorStats& after) {
  t.AddRow({Escape(set), absl::StrCat(after.count()), Num(before.rms_mm()), Num(after.rms_mm()),
            Num(before.mean_abs_mm()), Num(after.mean_abs_mm()), Num(before.max_abs_mm()),
            Num(after.max_abs_mm())});
}

std::string VerdictHtml(const Judgement& j) {
  std::string css = j.verdict == Verdict::kPass   ? "pass"
                    : j.verdict == Verdict::kFail ? "fail"
                                                  : "inconclusive";
  std::string out = absl::StrCat("<div class=\"verdict ", css, "\" id=\"verdict\"><span>",
                                 VerdictName(j.verdict), "</span><ul>");
  for (const std::string& r : j.reasons) absl::StrAppend(&out, "<li>", Escape(r), "</li>");
  return out + "</ul></div>\n";
}

// The heat map of result.parameter_correlation (|rho| > threshold flagged) and the table of
// the flagged pairs, or why there is none.
std::string CorrelationHtml(const calib::v1::CalibrationResult& r, double threshold) {
  std::string body = "<h3>Correlation of the identified parameters</h3>\n";
  if (!r.has_parameter_correlation() || r.parameter_correlation().parameters().empty()) {
    return body + NotInResult("Correlation matrix",
                              "This result carries no correlation matrix (computed by a calibd "
                              "older than the parameter_correlation field, or nothing was "
                              "identified).");
  }
  const calib::v1::ParameterCorrelation& pc = r.parameter_correlation();
  const int n = pc.parameters_size();
  if (pc.rho_size() != n * n) {
    return body +
           NotInResult("Correlation matrix",
                       absl::StrCat("The result's matrix has ", pc.rho_size(), " entries for ", n,
                                    " parameters (", n * n, " expected): it is not drawn."));
  }
  std::vector<MatrixCell> cells;
  Table flagged({"parameter", "parameter", "rho"}, "numbers");
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < n; ++k) {
      const double rho = pc.rho(i * n + k);
      const bool flag = i != k && std::abs(rho) > threshold;
      cells.push_back({pc.parameters(i), pc.parameters(k), rho, flag});
      if (flag && i < k) {
        flagged.AddRow({Escape(pc.parameters(i)), Escape(pc.parameters(k)), Num(rho, 3)}, "flag");
      }
    }
  }
  body += Chart("correlation", HeatmapSpec("correlation", cells),
                absl::StrCat("Correlation of the ", n,
                             " identified parameters (from the covariance of the standard "
                             "errors); outlined: |rho| > ",
                             Num(threshold, 3), "."));
  if (flagged.rows() == 0) {
    return body + absl::StrCat("<p>No pair has |rho| &gt; ", Num(threshold, 3), ".</p>\n");
  }
  return body + absl::StrCat("<p id=\"correlation-flagged\">", flagged.rows(),
                             " pairs with |rho| &gt; ", Num(threshold, 3),
                             ": the data separate them poorly (their errors trade off); more "
                             "varied poses decorrelate them.</p>\n",
                             flagged.Html());
}

std::string PoseList(const google::protobuf::RepeatedField<int32_t>& ids) {
  return Escape(absl::StrJoin(ids, ", "));
}

}  // namespace

std::string SummarySection(const ReportInput& input, const calib::v1::CalibrationResult& r,
                           const ReportOptions& options) {
  const calib::v1::Diagnostics& d = r.diagnostics();
  std::string robot = Escape(r.robot_name());
  if (input.robot != nullptr && !input.robot->description().empty()) {
    absl::StrAppend(&robot, " (", Escape(input.robot->description()), ")");
  }
  std::string session = Escape(input.job->session_id());
  if (input.session != nullptr && !input.session->display_name().empty()) {
    absl::StrAppend(&session, " (", Escape(input.session->display_name()), ")");
  }
  std::string body = VerdictHtml(JudgeResult(r, options));
  body += KeyValues({
      {"robot", robot},
      {"session", session},
      {"method", Escape(EnumLabel(calib::v1::Method_Name(r.method()), "METHOD_", "default"))},
      {"pairs", Escape(EnumLabel(calib::v1::PairMode_Name(r.pairs()), "PAIR_MODE_", "default"))},
      {"measurement model", Escape(EnumLabel(calib::v1::MeasurementModel_Name(r.model()),
                                             "MEASUREMENT_MODEL_", "default"))},
      {"identified parameters", absl::StrCat(d.num_identified(), " of ", d.num_parameters())},
      {"rank (scaled Jacobian at nominal)", absl::StrCat(d.rank())},
      {"condition number", Num(d.condition_number())},
      {"observability index", Num(d.observability_index())},
      {"estimated apex noise", absl::StrCat(Num(d.noise_sigma_mm()), " mm per axis")},
      {"converged", absl::StrCat(r.converged() ? "yes" : "<strong>no</strong>", " after ",
                                 r.iterations(), " iterations: ", Escape(r.termination_reason()))},
      {"poses",
       absl::StrCat(d.num_poses(), " (", d.num_train_poses(), " training, ", d.num_test_poses(),
                    " held out; reference pose ", d.reference_pose_id(), ")")},
      {"held-out poses", PoseList(d.test_pose_ids())},
  });
  Table t({"poses", "count", "RMS before [mm]", "RMS after [mm]", "mean before [mm]",
           "mean after [mm]", "max before [mm]", "max after [mm]"},
          "numbers");
  AddStatsRow(t, "training", r.stats().train_before(), r.stats().train_after());
  AddStatsRow(t, "held-out", r.stats().test_before(), r.stats().test_after());
  body += "<h3>Distance errors to the reference pose</h3>\n" + t.Html();
  return Section("summary", "Summary", body);
}

std::string ParameterSection(const calib::v1::CalibrationResult& r, const ReportOptions& options) {
  Table t({"parameter", "unit", "nominal", "identified", "delta", "+-2 std error", "status",
           "why fixed"},
          "numbers");
  std::vector<ValueWithError> mm, deg;
  for (const calib::v1::ParameterReport& p : r.parameters()) {
    const std::string status = p.identified() ? (p.freed() ? "identified (freed)" : "identified")
                                              : (p.pinned() ? "fixed (pinned)" : "fixed");
    t.AddRow(
        {Escape(p.name()), Escape(p.unit()), Num(p.nominal(), 7), Num(p.value(), 7), Num(p.delta()),
         p.identified() ? Num(2 * p.std_error(), 3) : "", Escape(status), Escape(p.fixed_reason())},
        p.identified() ? "" : "fixed");
    if (p.identified())
      (p.unit() == "deg" ? deg : mm).push_back({p.name(), p.delta(), 2 * p.std_error()});
  }
  std::string body = t.Html();
  if (!mm.empty()) {
    body += Chart("params_mm", ErrorBarsSpec("params_mm", mm, "delta (mm)"),
                  "Identified length parameters: identified - nominal, with +-2 std error.");
  }
  if (!deg.empty()) {
    body += Chart("params_deg", ErrorBarsSpec("params_deg", deg, "delta (deg)"),
                  "Identified angle parameters: identified - nominal, with +-2 std error.");
  }
  body += CorrelationHtml(r, options.correlation_flag_threshold);
  return Section("parameters", "Parameters", body);
}

std::string HistorySection(const calib::v1::CalibrationResult& r) {
  if (r.history().empty()) {
    return Section("iterations", "Iteration history",
                   NotInResult("Iteration history", "The result has no iteration records."));
  }
  std::vector<SeriesPoint> points;
  Table t(
      {"iteration", "training RMS [mm]", "held-out RMS [mm]", "step norm", "lambda", "accepted"},
      "numbers");
  for (const calib::v1::IterationRecord& it : r.history()) {
    if (it.rms_mm() > 0) points.push_back({"training RMS", 1.0 * it.iteration(), it.rms_mm()});
    if (it.test_rms_mm() > 0) {
      points.push_back({"held-out RMS", 1.0 * it.iteration(), it.test_rms_mm()});
    }
    t.AddRow({absl::StrCat(it.iteration()), Num(it.rms_mm()), Num(it.test_rms_mm()),
              Num(it.step_norm()), Num(it.lambda()), it.accepted() ? "yes" : "no"},
             it.accepted() ? "" : "fixed");
  }
  std::string body = Chart("history", LinesSpec("history", points, "iteration", "RMS (mm, log)"),
                           "RMS distance error per solver iteration (iteration 0: nominal).");
  return Section("iterations", "Iteration history", body + t.Html());
}

std::string KFoldSection(const calib::v1::CalibrationResult& r) {
  if (!r.has_kfold() || r.kfold().k() < 2) {
    return Section("kfold", "k-fold cross-validation",
                   "<p>Not requested for this job (CalibrationOptions.k_folds &lt; 2).</p>\n");
  }
  const calib::v1::KFoldStats& k = r.kfold();
  std::vector<BeforeAfter> rows;
  Table t({"fold", "held-out poses", "RMS before [mm]", "RMS after [mm]", "converged"}, "numbers");
  for (int i = 0; i < k.folds_size(); ++i) {
    const calib::v1::FoldResult& f = k.folds(i);
    rows.push_back({absl::StrCat(i + 1), f.test_before().rms_mm(), f.test_after().rms_mm()});
    t.AddRow({absl::StrCat(i + 1), absl::StrCat(f.test_pose_ids_size()),
              Num(f.test_before().rms_mm()), Num(f.test_after().rms_mm()),
              f.converged() ? "yes" : "no"});
  }
  std::string body = absl::StrCat(
      "<p>", k.k(), " folds: mean held-out RMS ", Num(k.mean_test_rms_before_mm()), " mm before, ",
      Num(k.mean_test_rms_after_mm()), " +- ", Num(k.std_test_rms_after_mm()), " mm after.</p>\n");
  body += Chart("kfold", BeforeAfterBarsSpec("kfold", rows, "fold", "held-out RMS (mm)"),
                "Held-out RMS distance error of each fold, before and after.");
  return Section("kfold", "k-fold cross-validation", body + t.Html());
}

}  // namespace calib::report::internal
