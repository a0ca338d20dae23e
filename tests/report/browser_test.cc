// The report in a real browser (headless Chromium): the charts are drawn, with the right
// number of marks, and the page logs nothing to the console. Writes report.html and
// screenshots to this test's build directory (CALIB_REPORT_OUT_DIR) for people to open.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "calib/report/report.h"
#include "chromium.h"
#include "fixture.h"
#include "served_report.h"

namespace calib::report {
namespace {

// (Not HasSubstr: a failure would print the whole 500 kB page.)
bool Contains(const std::string& dom, const std::string& text) {
  return absl::StrContains(dom, text);
}

class BrowserTest : public ::testing::Test {
 protected:
  void SetUp() override {
    absl::StatusOr<std::string> chromium = testing::FindChromium();
    // A missing browser is a failure, not a skip: CI must not pass without this check.
    ASSERT_TRUE(chromium.ok()) << chromium.status();
    work_ = std::filesystem::path(::testing::TempDir()) /
            absl::StrCat("report_browser_", ::testing::UnitTest::GetInstance()->random_seed(), "_",
                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(work_);
    std::filesystem::create_directories(CALIB_REPORT_OUT_DIR);
  }

  // Renders `data` to <out dir>/<name>.html, loads it, takes a screenshot <name>.png.
  testing::PageLoad LoadReport(const testing::JobData& data, const std::string& name) {
    ReportOptions o;
    o.generated_at = absl::FromUnixSeconds(1700000100);
    absl::StatusOr<std::string> page = RenderJobReport(data.Input(), o);
    EXPECT_TRUE(page.ok()) << page.status();
    return LoadHtml(page.value_or(""), name);
  }

  // Writes `page` to <out dir>/<name>.html, loads it, takes a screenshot <name>.png.
  testing::PageLoad LoadHtml(const std::string& page, const std::string& name) {
    const std::string html = absl::StrCat(CALIB_REPORT_OUT_DIR, "/", name, ".html");
    std::ofstream(html) << page;
    absl::StatusOr<testing::PageLoad> load = testing::LoadPage(html, work_.string());
    EXPECT_TRUE(load.ok()) << load.status();
    const std::string png = absl::StrCat(CALIB_REPORT_OUT_DIR, "/", name, ".png");
    EXPECT_TRUE(testing::Screenshot(html, png, work_.string(), 1280, 7000).ok());
    EXPECT_GT(std::filesystem::file_size(png), 20000u) << png;
    return load.value_or(testing::PageLoad{});
  }

  std::filesystem::path work_;
};

// Every chart of a real run's page drew with the right number of marks, and the page
// logged nothing: `accepted_scans` bars in the capture chart, 4 folds.
void ExpectEveryChartDrawn(const testing::PageLoad& p, const calib::v1::CalibrationResult& r,
                           int accepted_scans) {
  EXPECT_TRUE(p.console.empty()) << absl::StrJoin(p.console, "\n");
  // All charts ran: errors (2), histograms (2), residuals, params (2), correlation,
  // captures, history, k-fold.
  EXPECT_TRUE(Contains(p.dom, "data-charts-rendered=\"11\"")) << p.log;

  const int train = r.diagnostics().train_pose_ids_size() - 1;  // without the reference
  const int test = r.diagnostics().test_pose_ids_size();
  EXPECT_EQ(testing::CountMarkItems(p.dom, "errors_train_before"), train);
  EXPECT_EQ(testing::CountMarkItems(p.dom, "errors_train_after"), train);
  EXPECT_EQ(testing::CountMarkItems(p.dom, "errors_test_before"), test);
  EXPECT_EQ(testing::CountMarkItems(p.dom, "errors_test_after"), test);
  EXPECT_EQ(testing::CountMarkItems(p.dom, "residuals_points"), (train + test) * 6);
  EXPECT_GE(testing::CountMarkItems(p.dom, "hist_before_bins"), 3);
  EXPECT_GE(testing::CountMarkItems(p.dom, "hist_after_bins"), 3);
  int mm = 0, deg = 0;
  for (const calib::v1::ParameterReport& q : r.parameters()) {
    if (q.identified()) ++(q.unit() == "deg" ? deg : mm);
  }
  EXPECT_EQ(testing::CountMarkItems(p.dom, "params_mm_points"), mm);
  EXPECT_EQ(testing::CountMarkItems(p.dom, "params_mm_rules"), mm);
  EXPECT_EQ(testing::CountMarkItems(p.dom, "params_deg_points"), deg);
  EXPECT_EQ(mm + deg, r.diagnostics().num_identified());
  // The heat map: one cell per matrix entry, a label on each flagged off-diagonal cell.
  const calib::v1::ParameterCorrelation& pc = r.parameter_correlation();
  ASSERT_EQ(pc.parameters_size(), mm + deg);
  int flagged = 0;
  for (int i = 0; i < pc.rho_size(); ++i) {
    flagged += i / pc.parameters_size() != i % pc.parameters_size() && std::abs(pc.rho(i)) > 0.8;
  }
  EXPECT_EQ(testing::CountMarkItems(p.dom, "correlation_cells"), pc.rho_size());
  EXPECT_EQ(testing::CountMarkItems(p.dom, "correlation_flags"), flagged);
  EXPECT_GT(flagged, 0);  // the RB5-850 distance problem has strongly correlated pairs
  EXPECT_EQ(testing::CountMarkItems(p.dom, "captures_rms_bars"), accepted_scans);
  EXPECT_EQ(testing::CountMarkItems(p.dom, "kfold_after"), 4);
  int history_points = 0;
  for (const calib::v1::IterationRecord& it : r.history()) {
    history_points += (it.rms_mm() > 0) + (it.test_rms_mm() > 0);
  }
  EXPECT_EQ(testing::CountMarkItems(p.dom, "history_points"), history_points);
  EXPECT_EQ(testing::CountMarkItems(p.dom, "history_lines"), 2);
  // The real run passes the default thresholds, and the rejected scan is listed.
  EXPECT_TRUE(Contains(p.dom, "class=\"verdict pass\""));
  EXPECT_TRUE(Contains(p.dom, "class=\"rejected\""));
  EXPECT_FALSE(Contains(p.dom, "class=\"warning\""));  // recomputed == result's stats
}

TEST_F(BrowserTest, RealRunReportDrawsEveryChart) {
  const testing::JobData d = testing::RealRunJob();
  ASSERT_TRUE(d.job.has_result());
  ExpectEveryChartDrawn(LoadReport(d, "report"), d.job.result(), 64);
}

// The same checks on the page calibd serves (GetJobReport) for a job it ran on scans
// uploaded to it: report_calibd.html / .png.
TEST_F(BrowserTest, ReportFetchedThroughCalibdDrawsEveryChart) {
  absl::StatusOr<testing::ServedReport> served =
      testing::ReportThroughCalibd((work_ / "calibd-data").string());
  ASSERT_TRUE(served.ok()) << served.status();
  EXPECT_EQ(served->accepted_scans, 64);
  EXPECT_EQ(served->report.content_type(), "text/html; charset=utf-8");
  const testing::PageLoad p = LoadHtml(served->report.content(), "report_calibd");
  ExpectEveryChartDrawn(p, served->job.result(), served->accepted_scans);
  EXPECT_TRUE(Contains(p.dom, served->job.job_id()));
  EXPECT_TRUE(Contains(p.dom, "virtual RB5-850 cell (through calibd)"));
}

TEST_F(BrowserTest, HostileNamesStayText) {
  testing::JobData d = testing::HandMadeJob();
  const std::string evil =
      "</script><script>document.documentElement.setAttribute('data-pwned','1')</script>";
  d.job.set_display_name(evil);
  d.job.mutable_result()->mutable_parameters(0)->set_name("a1" + evil);
  d.captures[7].set_rejection_reason(evil);
  const testing::PageLoad p = LoadReport(d, "report_hostile");
  EXPECT_TRUE(p.console.empty()) << absl::StrJoin(p.console, "\n");
  EXPECT_FALSE(Contains(p.dom, "data-pwned=\"1\""));  // the injected script never ran
  EXPECT_TRUE(Contains(p.dom, "data-charts-rendered=\"10\""));
  EXPECT_EQ(testing::CountMarkItems(p.dom, "params_mm_points"), 1);  // "a1</script>..."
  EXPECT_EQ(testing::CountMarkItems(p.dom, "errors_test_before"), 2);
}

TEST_F(BrowserTest, FailedJobReportHasNoCharts) {
  testing::JobData d = testing::HandMadeJob();
  testing::EndUnsuccessfully(calib::v1::JOB_STATE_FAILED, 9,
                             "session has 3 accepted captures; the method needs 8", &d);
  const testing::PageLoad p = LoadReport(d, "report_failed");
  EXPECT_TRUE(p.console.empty()) << absl::StrJoin(p.console, "\n");
  EXPECT_TRUE(Contains(p.dom, "FAILED_PRECONDITION: session has 3 accepted captures"));
  EXPECT_FALSE(Contains(p.dom, "role-mark"));
}

}  // namespace
}  // namespace calib::report
