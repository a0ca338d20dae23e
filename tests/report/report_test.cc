// RenderJobReport, ReportOptions and the verdict, on inputs built by hand (fixture.h).
#include "calib/report/report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "absl/strings/match.h"
#include "fixture.h"

namespace calib::report {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

int Count(const std::string& haystack, const std::string& needle) {
  int n = 0;
  for (size_t pos = haystack.find(needle); pos != std::string::npos;
       pos = haystack.find(needle, pos + 1)) {
    ++n;
  }
  return n;
}

std::string Render(const testing::JobData& d, const ReportOptions& o = {}) {
  absl::StatusOr<std::string> page = RenderJobReport(d.Input(), o);
  EXPECT_TRUE(page.ok()) << page.status();
  return page.ok() ? *page : "";
}

TEST(ReportOptions, DefaultsAreValid) { EXPECT_TRUE(ReportOptions().Validate().ok()); }

TEST(ReportOptions, NamesTheBadField) {
  ReportOptions o;
  o.max_test_rms_after_mm = 0;
  EXPECT_THAT(o.Validate().message(), HasSubstr("max_test_rms_after_mm"));
  o = {};
  o.min_rms_reduction_percent = 100;
  EXPECT_THAT(o.Validate().message(), HasSubstr("min_rms_reduction_percent"));
  o = {};
  o.min_rms_reduction_percent = -1;
  EXPECT_THAT(o.Validate().message(), HasSubstr("min_rms_reduction_percent"));
  o = {};
  o.correlation_flag_threshold = 1.5;
  EXPECT_THAT(o.Validate().message(), HasSubstr("correlation_flag_threshold"));
  o = {};
  o.max_test_rms_after_mm = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(o.Validate().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(RenderJobReport(testing::HandMadeJob().Input(), o).status().code(),
            absl::StatusCode::kInvalidArgument);
}

calib::v1::CalibrationResult ResultWith(double before_mm, double after_mm, int count,
                                        bool converged = true) {
  calib::v1::CalibrationResult r;
  r.set_converged(converged);
  r.mutable_stats()->mutable_test_before()->set_rms_mm(before_mm);
  r.mutable_stats()->mutable_test_after()->set_rms_mm(after_mm);
  r.mutable_stats()->mutable_test_after()->set_count(count);
  return r;
}

TEST(JudgeResult, PassesAtTheThresholdsAndFailsJustPastThem) {
  ReportOptions o;
  o.max_test_rms_after_mm = 0.1;
  o.min_rms_reduction_percent = 50;
  EXPECT_EQ(JudgeResult(ResultWith(0.2, 0.1, 13), o).verdict, Verdict::kPass);
  EXPECT_EQ(JudgeResult(ResultWith(0.2, 0.1000001, 13), o).verdict, Verdict::kFail);
  // Reduction 49.9 %: the RMS threshold holds, the reduction does not.
  EXPECT_EQ(JudgeResult(ResultWith(0.1, 0.0501, 13), o).verdict, Verdict::kFail);
  EXPECT_EQ(JudgeResult(ResultWith(0.1, 0.05, 13), o).verdict, Verdict::kPass);
}

TEST(JudgeResult, NotConvergedFailsAndNoTestSetIsInconclusive) {
  const ReportOptions o;
  const Judgement nc = JudgeResult(ResultWith(0.7, 0.03, 13, false), o);
  EXPECT_EQ(nc.verdict, Verdict::kFail);
  EXPECT_THAT(nc.reasons.front(), HasSubstr("did not converge"));
  const Judgement none = JudgeResult(ResultWith(0, 0, 0), o);
  EXPECT_EQ(none.verdict, Verdict::kInconclusive);
  EXPECT_THAT(none.reasons.front(), HasSubstr("no held-out poses"));
  EXPECT_STREQ(VerdictName(Verdict::kInconclusive), "INCONCLUSIVE");
}

TEST(RenderJobReport, SucceededJobHasEverySection) {
  ReportOptions lenient;
  lenient.max_test_rms_after_mm = 1.0;  // the fixture's held-out RMS after is ~0.46 mm
  const std::string page = Render(testing::HandMadeJob(), lenient);
  for (const char* id : {"summary", "pose-errors", "joint-residuals", "parameters", "captures",
                         "iterations", "kfold", "provenance"}) {
    EXPECT_THAT(page, HasSubstr(std::string("<section id=\"") + id + "\"")) << id;
  }
  for (const char* chart : {"errors_train", "errors_test", "hist_before", "hist_after", "residuals",
                            "params_mm", "params_deg", "captures_rms", "history", "kfold"}) {
    EXPECT_THAT(page, HasSubstr(std::string("data-vega-target=\"chart-") + chart + "\"")) << chart;
  }
  EXPECT_THAT(page, HasSubstr("face 2 has 37 points, at least 200 needed"));
  EXPECT_THAT(page, HasSubstr("dependent on a1"));
  EXPECT_THAT(page, HasSubstr("Correlation matrix: not in this result."));
  EXPECT_THAT(page, HasSubstr("window.vega=vega"));  // the library is inlined
  EXPECT_THAT(page, Not(HasSubstr("src=\"http")));   // and nothing is fetched
  EXPECT_THAT(page, HasSubstr("class=\"verdict pass\""));
}

// The heat map comes from result.parameter_correlation: pairs above the threshold are
// flagged (and listed once each); a matrix of the wrong size is reported, not drawn.
TEST(RenderJobReport, CorrelationHeatMapFlagsStrongPairs) {
  testing::JobData d = testing::HandMadeJob();
  calib::v1::ParameterCorrelation* c = d.job.mutable_result()->mutable_parameter_correlation();
  for (const char* name : {"a1", "theta1", "tool_x"}) c->add_parameters(name);
  for (double rho : {1.0, -0.85, 0.3, -0.85, 1.0, 0.79, 0.3, 0.79, 1.0}) c->add_rho(rho);
  std::string page = Render(d);
  EXPECT_THAT(page, HasSubstr("data-vega-target=\"chart-correlation\""));
  EXPECT_THAT(page, HasSubstr("1 pairs with |rho| &gt; 0.8"));
  EXPECT_THAT(page, HasSubstr("<td>a1</td><td>theta1</td><td>-0.85</td>"));
  EXPECT_THAT(page, Not(HasSubstr("<td>theta1</td><td>tool_x</td>")));  // 0.79: not flagged
  ReportOptions low;
  low.correlation_flag_threshold = 0.5;
  EXPECT_THAT(Render(d, low), HasSubstr("2 pairs with |rho| &gt; 0.5"));
  // At the threshold itself a pair is not flagged (|rho| must exceed it): 0.79 of
  // theta1 / tool_x with the threshold 0.79 leaves a1 / theta1 alone.
  ReportOptions at;
  at.correlation_flag_threshold = 0.79;
  EXPECT_THAT(Render(d, at), HasSubstr("1 pairs with |rho| &gt; 0.79"));
  c->add_rho(0.0);  // 10 entries for 3 parameters
  page = Render(d);
  EXPECT_THAT(page, HasSubstr("has 10 entries for 3 parameters (9 expected)"));
  EXPECT_THAT(page, Not(HasSubstr("chart-correlation")));
}

TEST(RenderJobReport, VerdictFollowsTheOptions) {
  ReportOptions strict;
  strict.max_test_rms_after_mm = 0.4;  // the fixture's held-out RMS after is ~0.46 mm
  EXPECT_THAT(Render(testing::HandMadeJob(), strict), HasSubstr("class=\"verdict fail\""));
  strict.max_test_rms_after_mm = 0.5;
  EXPECT_THAT(Render(testing::HandMadeJob(), strict), HasSubstr("class=\"verdict pass\""));
}

TEST(RenderJobReport, InputStringsCannotBreakOutOfTheirElements) {
  testing::JobData d = testing::HandMadeJob();
  const std::string evil = "</script><script>document.title='pwned'</script><!--";
  d.job.set_display_name(evil);
  d.session.set_display_name(evil);
  d.job.mutable_result()->mutable_parameters(0)->set_name("a1" + evil);  // chart data (JSON)
  d.job.mutable_result()->mutable_parameters(1)->set_fixed_reason(evil);
  d.job.mutable_result()->set_termination_reason(evil);
  d.captures[7].set_rejection_reason(evil);
  const std::string page = Render(d);
  EXPECT_THAT(page, Not(HasSubstr(evil)));
  EXPECT_THAT(page, Not(HasSubstr("<!--")));
  EXPECT_THAT(page, HasSubstr("&lt;/script&gt;&lt;script&gt;"));
  EXPECT_THAT(page, HasSubstr("\\u003c/script\\u003e"));
  // Every <script> element the page opens is closed exactly once.
  EXPECT_EQ(Count(page, "<script"), Count(page, "</script>"));
}

TEST(RenderJobReport, FailedJobSaysWhatHappenedInsteadOfPlots) {
  testing::JobData d = testing::HandMadeJob();
  testing::EndUnsuccessfully(calib::v1::JOB_STATE_FAILED, 4, "job exceeded its deadline of 30 s",
                             &d);
  const std::string page = Render(d);
  EXPECT_THAT(page, HasSubstr("The job failed with DEADLINE_EXCEEDED: job exceeded its deadline"));
  EXPECT_THAT(page, HasSubstr("no plots"));
  EXPECT_THAT(page, Not(HasSubstr("data-vega-target")));
  EXPECT_THAT(page, Not(HasSubstr("window.vega")));
  EXPECT_THAT(page, Not(HasSubstr("id=\"summary\"")));
}

TEST(RenderJobReport, CancelledAndRunningJobs) {
  testing::JobData d = testing::HandMadeJob();
  testing::EndUnsuccessfully(calib::v1::JOB_STATE_CANCELLED, 1, "cancelled by the user", &d);
  EXPECT_THAT(Render(d), HasSubstr("The job cancelled with CANCELLED: cancelled by the user"));
  d.job.clear_error();
  d.job.set_state(calib::v1::JOB_STATE_RUNNING);
  d.job.mutable_progress()->set_stage("identifying");
  const std::string page = Render(d);
  EXPECT_THAT(page, HasSubstr("not done yet"));
  EXPECT_THAT(page, HasSubstr("identifying"));
}

TEST(RenderJobReport, RejectsBadInput) {
  testing::JobData d = testing::HandMadeJob();
  ReportInput in = d.Input();
  in.captures.push_back(nullptr);
  EXPECT_THAT(RenderJobReport(in).status().message(), HasSubstr("captures[8] is null"));
  in.job = nullptr;
  EXPECT_EQ(RenderJobReport(in).status().code(), absl::StatusCode::kInvalidArgument);
  d.job.clear_result();
  EXPECT_THAT(RenderJobReport(d.Input()).status().message(), HasSubstr("GetJob"));
}

TEST(RenderJobReport, WithoutCapturesTheSectionsSaySo) {
  testing::JobData d = testing::HandMadeJob();
  ReportInput in = d.Input();
  in.captures.clear();
  absl::StatusOr<std::string> page = RenderJobReport(in);
  ASSERT_TRUE(page.ok()) << page.status();
  EXPECT_THAT(*page, HasSubstr("Per-pose distance errors: not in this result."));
  EXPECT_THAT(*page, Not(HasSubstr("chart-errors_train")));
  EXPECT_THAT(*page, HasSubstr("(no captures given)"));
}

TEST(RenderJobReport, ProvenanceUsesTheGivenTimeAndVersion) {
  ReportOptions o;
  o.generated_at = absl::FromUnixSeconds(1700000100);
  const std::string page = Render(testing::HandMadeJob(), o);
  EXPECT_THAT(page, HasSubstr("2023-11-14T22:15:00Z"));
  EXPECT_THAT(page, HasSubstr("2023-11-14T22:13:20.000Z"));  // create_time
  EXPECT_THAT(page, HasSubstr("fnv1a64:"));
  EXPECT_THAT(page, HasSubstr("&quot;k_folds&quot;: 2"));
}

}  // namespace
}  // namespace calib::report
