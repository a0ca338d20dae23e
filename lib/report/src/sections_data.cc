// Sections that need the captures: per-pose distance errors (Fig. 15/16), errors against
// joint angles, apex quality.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "html.h"
#include "pose_errors.h"
#include "sections.h"
#include "vega_specs.h"

namespace calib::report::internal {
namespace {

std::vector<BeforeAfter> AbsErrors(const PoseErrors& e, bool test) {
  std::vector<BeforeAfter> rows;
  for (const PoseError& p : e.poses) {
    if (p.test == test) {
      rows.push_back({absl::StrCat(p.pose_id), std::abs(p.before_mm), std::abs(p.after_mm)});
    }
  }
  return rows;
}

std::string ErrorCharts(const PoseErrors& e) {
  std::string body;
  for (bool test : {false, true}) {
    const std::string name = test ? "errors_test" : "errors_train";
    const std::vector<BeforeAfter> rows = AbsErrors(e, test);
    if (rows.empty()) {
      absl::StrAppend(&body, "<p>No ", test ? "held-out" : "training", " poses.</p>\n");
      continue;
    }
    body += Chart(name, BeforeAfterBarsSpec(name, rows, "pose", "|distance error| (mm)"),
                  absl::StrCat("Distance error to reference pose ", e.reference_pose_id,
                               " of each ", test ? "held-out" : "training",
                               " pose, nominal model and calibrated model (paper Fig. 15)."));
  }
  std::vector<double> before, after;
  for (const PoseError& p : e.poses) {
    before.push_back(std::abs(p.before_mm));
    after.push_back(std::abs(p.after_mm));
  }
  body += "<h3>Distribution (paper Fig. 16)</h3>\n<div class=\"row\">";
  body += Chart("hist_before", HistogramSpec("hist_before", before, "|error| before (mm)"),
                "Nominal model, all poses.");
  body += Chart("hist_after", HistogramSpec("hist_after", after, "|error| after (mm)"),
                "Calibrated model, all poses.");
  return body + "</div>\n";
}

std::string JointCharts(const PoseErrors& e) {
  std::vector<PanelPoint> points;
  for (const PoseError& p : e.poses) {
    for (size_t j = 0; j < p.joints_deg.size(); ++j) {
      points.push_back({absl::StrCat("q", j + 1), p.test ? "held-out" : "training", p.joints_deg[j],
                        p.after_mm});
    }
  }
  return Chart("residuals",
               PanelScatterSpec("residuals", points, "joint angle (deg)", "error (mm)"),
               "Signed distance error after calibration against each joint angle: a trend "
               "shows an error the geometric model does not capture (e.g. joint compliance, "
               "gear eccentricity).");
}

// The feature columns of a capture row (empty without a feature result).
void AppendFeatureCells(const calib::v1::Capture& c, std::vector<std::string>& cells) {
  if (!c.has_feature()) {
    cells.insert(cells.end(), {"", "", "", "", ""});
    return;
  }
  const calib::v1::FeatureResult& f = c.feature();
  std::string faces;
  for (const calib::v1::FaceQuality& q : f.faces()) {
    absl::StrAppend(&faces, faces.empty() ? "" : " / ", q.point_count());
  }
  cells.insert(cells.end(), {absl::StrCat(f.points_used()), Num(f.rms_residual_mm()),
                             Num(f.orthogonality_error_deg()), Num(f.condition_number()), faces});
}

}  // namespace

std::string PoseErrorSections(const calib::v1::CalibrationResult& result,
                              const std::vector<const calib::v1::Capture*>& captures) {
  constexpr const char* kTitle = "Distance errors per pose";
  if (captures.empty()) {
    return Section("pose-errors", kTitle,
                   NotInResult("Per-pose distance errors",
                               "The result holds only the statistics of the summary; the page "
                               "recomputes per-pose errors from the session's captures, and "
                               "none were given."));
  }
  absl::StatusOr<PoseErrors> e = ComputePoseErrors(result, captures);
  if (!e.ok()) {
    return Section("pose-errors", kTitle,
                   absl::StrCat("<p class=\"missing\">Could not recompute the per-pose errors: ",
                                Escape(e.status().ToString()), "</p>\n"));
  }
  std::string body =
      "<p>Recomputed from the captures (measured apexes, joint angles) and the result's "
      "nominal and calibrated models.</p>\n";
  for (const std::string& w : e->warnings) {
    absl::StrAppend(&body, "<p class=\"warning\">", Escape(w), "</p>\n");
  }
  body += ErrorCharts(*e);
  return Section("pose-errors", kTitle, body) +
         Section("joint-residuals", "Errors against joint angles", JointCharts(*e));
}

std::string CaptureSection(const std::vector<const calib::v1::Capture*>& captures, bool chart) {
  constexpr const char* kTitle = "Captures: apex quality";
  if (captures.empty()) {
    return Section("captures", kTitle,
                   NotInResult("Captures", "No captures were given (ReportInput.captures)."));
  }
  std::vector<const calib::v1::Capture*> sorted = captures;
  std::sort(sorted.begin(), sorted.end(),
            [](const auto* a, const auto* b) { return a->pose_id() < b->pose_id(); });
  Table t({"pose", "state", "source", "points in scan", "points used", "fit RMS [mm]",
           "orthogonality [deg]", "condition", "face points", "rejection reason"},
          "numbers");
  std::vector<LabeledValue> rms;
  int rejected = 0;
  for (const calib::v1::Capture* c : sorted) {
    const bool accepted = c->state() == calib::v1::CAPTURE_STATE_ACCEPTED;
    rejected += accepted ? 0 : 1;
    std::vector<std::string> cells = {
        absl::StrCat(c->pose_id()),
        Escape(EnumLabel(calib::v1::CaptureState_Name(c->state()), "CAPTURE_STATE_", "unknown")),
        Escape(EnumLabel(calib::v1::CaptureSource_Name(c->source()), "CAPTURE_SOURCE_", "unknown")),
        absl::StrCat(c->point_count())};
    AppendFeatureCells(*c, cells);
    cells.push_back(Escape(c->rejection_reason()));
    t.AddRow(std::move(cells), accepted ? "" : "rejected");
    if (accepted && c->has_feature()) {
      rms.push_back({absl::StrCat(c->pose_id()), c->feature().rms_residual_mm()});
    }
  }
  std::string body = absl::StrCat("<p>", sorted.size(), " captures, ", sorted.size() - rejected,
                                  " accepted, ", rejected, " rejected.</p>\n");
  if (chart && !rms.empty()) {
    body += Chart("captures_rms", BarsSpec("captures_rms", rms, "pose", "fit RMS (mm)"),
                  "RMS point-to-face distance of the jig fit of each accepted scan.");
  }
  return Section("captures", kTitle, body + t.Html());
}

}  // namespace calib::report::internal
