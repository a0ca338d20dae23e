// RenderJobReport: validates the input and assembles the page from the sections.
#include "calib/report/report.h"

#include <string>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "calib/base/status_macros.h"
#include "calib/v1/capture.pb.h"
#include "calib/v1/job.pb.h"
#include "html.h"
#include "sections.h"
#include "vega_bundle.h"

namespace calib::report {
namespace {

using internal::Escape;

constexpr const char kStyle[] = R"css(
body{font:14px/1.45 system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:0;color:#222;background:#fafafa}
header{background:#263238;color:#fff;padding:16px 32px}header h1{margin:0 0 4px;font-size:22px}
header p{margin:0;color:#cfd8dc}nav{padding:8px 32px;background:#eceff1;font-size:13px}
nav a{margin-right:14px;color:#1565c0;text-decoration:none}main{padding:0 32px 32px;max-width:1200px}
section{background:#fff;border:1px solid #e0e0e0;border-radius:6px;padding:8px 20px 16px;margin:18px 0}
h2{font-size:18px;border-bottom:1px solid #eee;padding-bottom:4px}h3{font-size:15px;margin:18px 0 6px}
table{border-collapse:collapse;font-size:12.5px;margin:8px 0}th,td{border:1px solid #ddd;padding:3px 7px;text-align:left}
th{background:#f5f5f5}table.numbers td{font-variant-numeric:tabular-nums;white-space:nowrap}
table.numbers td:last-child{white-space:normal}
tr.fixed td{color:#777}tr.rejected td{background:#fff3e0}
dl.kv{display:grid;grid-template-columns:max-content auto;gap:3px 16px;margin:8px 0}dl.kv dt{color:#555}dl.kv dd{margin:0}
.verdict{border-radius:6px;padding:8px 14px;margin:10px 0;display:flex;gap:18px;align-items:center}
.verdict span{font-weight:700;font-size:20px}.verdict ul{margin:0;padding-left:18px}
.pass{background:#e8f5e9;border:1px solid #66bb6a}.fail{background:#ffebee;border:1px solid #ef5350}
.inconclusive{background:#fffde7;border:1px solid #fdd835}
.missing{color:#6d4c41;background:#efebe9;padding:6px 10px;border-radius:4px}
.warning{color:#e65100}.failure{font-size:15px;color:#b71c1c}
figure{margin:10px 0}figcaption{font-size:12px;color:#555}.row{display:flex;flex-wrap:wrap;gap:24px}
pre{background:#f5f5f5;padding:8px;overflow:auto;font-size:12px}
)css";

// Renders every <script type="application/json" data-vega-target> spec into its <div>,
// then marks the document with the number of charts drawn (the browser test waits for it).
constexpr const char kRenderScript[] = R"js(
(function(){
  var specs = document.querySelectorAll('script[type="application/json"][data-vega-target]');
  var runs = [];
  specs.forEach(function(s){
    var target = document.getElementById(s.getAttribute('data-vega-target'));
    var view = new vega.View(vega.parse(JSON.parse(s.textContent)),
                             {renderer: 'svg', container: target, hover: true});
    runs.push(view.runAsync());
  });
  Promise.all(runs).then(function(){
    document.documentElement.setAttribute('data-charts-rendered', String(runs.length));
  }, function(e){ console.error('calib report: a chart failed: ' + e); });
})();
)js";

std::string ModelTexts(const calib::v1::CalibrationResult& r) {
  return absl::StrCat("<details><summary>Calibrated model (model file, YAML)</summary><pre>",
                      Escape(r.calibrated_model_text()),
                      "</pre></details>\n<details><summary>Nominal model</summary><pre>",
                      Escape(r.nominal_model_text()), "</pre></details>\n");
}

absl::Status CheckInput(const ReportInput& input) {
  if (input.job == nullptr) return absl::InvalidArgumentError("ReportInput.job is null");
  for (size_t i = 0; i < input.captures.size(); ++i) {
    if (input.captures[i] == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat("ReportInput.captures[", i, "] is null"));
    }
  }
  if (input.job->state() == calib::v1::JOB_STATE_SUCCEEDED && !input.job->has_result()) {
    return absl::InvalidArgumentError(
        absl::StrCat("job ", input.job->job_id(),
                     " SUCCEEDED but the message carries no result (ListJobs leaves it out: "
                     "fetch the job with GetJob)"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::string> RenderJobReport(const ReportInput& input,
                                            const ReportOptions& options) {
  RETURN_IF_ERROR(options.Validate());
  RETURN_IF_ERROR(CheckInput(input));
  const calib::v1::Job& job = *input.job;
  const std::string name = job.display_name().empty() ? job.job_id() : job.display_name();
  const std::string title =
      options.title.empty() ? absl::StrCat("Calibration report: ", name) : options.title;
  const std::string state =
      internal::EnumLabel(calib::v1::JobState_Name(job.state()), "JOB_STATE_", "unknown");

  std::string sections;
  std::string nav;
  if (job.state() == calib::v1::JOB_STATE_SUCCEEDED) {
    const calib::v1::CalibrationResult& r = job.result();
    sections = internal::SummarySection(input, r, options) +
               internal::PoseErrorSections(r, input.captures) +
               internal::ParameterSection(r, options) +
               internal::CaptureSection(input.captures, true) + internal::HistorySection(r) +
               internal::KFoldSection(r);
    nav =
        "<a href=\"#summary\">summary</a><a href=\"#pose-errors\">errors per pose</a>"
        "<a href=\"#joint-residuals\">errors vs joints</a><a href=\"#parameters\">parameters</a>"
        "<a href=\"#captures\">captures</a><a href=\"#iterations\">iterations</a>"
        "<a href=\"#kfold\">k-fold</a><a href=\"#provenance\">provenance</a>";
  } else {
    sections = internal::JobStateSection(job) + internal::CaptureSection(input.captures, false);
    nav =
        "<a href=\"#job-state\">what happened</a><a href=\"#captures\">captures</a>"
        "<a href=\"#provenance\">provenance</a>";
  }
  sections += internal::ProvenanceSection(input, options.generated_at.value_or(absl::Now()));
  if (job.state() == calib::v1::JOB_STATE_SUCCEEDED) sections += ModelTexts(job.result());

  std::string page = absl::StrCat(
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
      "<title>",
      Escape(title), "</title><style>", kStyle, "</style></head>\n<body>\n<header><h1>",
      Escape(title), "</h1><p>job ", Escape(job.job_id()), " &middot; session ",
      Escape(job.session_id()), " &middot; ", Escape(state), "</p></header>\n<nav>", nav,
      "</nav>\n<main>\n", sections, "</main>\n");
  // Only a page with charts carries the charting library.
  if (absl::StrContains(sections, "data-vega-target")) {
    absl::StrAppend(&page, "<script>", internal::VegaBundleScript(), "</script>\n<script>",
                    kRenderScript, "</script>\n");
  }
  absl::StrAppend(&page, "</body></html>\n");
  return page;
}

}  // namespace calib::report
