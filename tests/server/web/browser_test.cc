// The web view in headless Chromium (Debian's chromium): a running calibd with tokens on,
// the data of a real calibration through calibd (tests/report served_report) plus a
// session with a hostile name, and a calibration held RUNNING by a hook. Each page is
// opened the browser way (?token= once, then the HttpOnly cookie): its elements exist
// after the scripts ran, nothing reaches the console, the hostile name stays text, the
// jobs page's script polled the JSON endpoint, and the report draws its charts.
// Screenshots go to CALIB_WEB_OUT_DIR (build/tests/server/web/web-*.png).
#include <gmock/gmock.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "calib/storage/store.h"
#include "calib/v1/job.grpc.pb.h"
#include "chromium.h"
#include "served_report.h"
#include "server/server.h"
#include "support/temp_dir.h"
#include "tests/server/test_util.h"
#include "web_test_util.h"

namespace calib::server {
namespace {

namespace rt = ::calib::report::testing;
using ::testing::HasSubstr;
using ::testing::Not;

constexpr char kToken[] = "engineer-secret-1";  // testutil::kEngineerToken's
constexpr char kHostile[] = "<img src=x onerror=\"document.body.dataset.pwned=1\">";

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

// The part of `dom` from the element with id `id` to the end of its table.
std::string TableOf(const std::string& dom, const std::string& id) {
  const size_t start = dom.find(absl::StrCat("id=\"", id, "\""));
  if (start == std::string::npos) return "";
  return dom.substr(start, dom.find("</table>", start) - start);
}

TEST(WebBrowserTest, PagesRenderWithoutConsoleErrorsAndPollLiveProgress) {
  ASSERT_TRUE(rt::FindChromium().ok()) << rt::FindChromium().status();
  calib::testing::TempDir dir("calib-web-browser");
  const std::string data = dir.File("data");
  absl::StatusOr<rt::ServedReport> served = rt::ReportThroughCalibd(data);
  ASSERT_TRUE(served.ok()) << served.status();
  const std::string session = served->job.session_id();
  const std::string done_job = served->job.job_id();
  {
    std::unique_ptr<storage::Store> store = testutil::OpenStore(data + "/calib.db");
    ASSERT_NE(store, nullptr);
    ASSERT_FALSE(testutil::CreateRb5Session(*store, kHostile).empty());
  }

  // A calibration that stays RUNNING (after its first solver iteration) until released.
  std::mutex mu;
  std::condition_variable cv;
  bool reached = false;
  bool release = false;
  ServerHooks hooks;
  hooks.runner.on_progress = [&](const std::string&, int iteration) {
    if (iteration < 1) return;
    std::unique_lock<std::mutex> lock(mu);
    reached = true;
    cv.notify_all();
    cv.wait(lock, [&] { return release; });
  };
  ServerConfig config;
  config.port = 0;
  config.bind = "127.0.0.1";
  config.data_dir = data;
  config.workers = 1;
  config.drain_seconds = 0;
  config.http_port = 0;
  config.auth_tokens_file = dir.File("tokens.yaml");
  { std::ofstream(config.auth_tokens_file) << testutil::TokensYaml({testutil::kEngineerToken}); }
  absl::StatusOr<std::unique_ptr<CalibServer>> server = CalibServer::Start(config, hooks);
  ASSERT_TRUE(server.ok()) << server.status();
  auto stub = calib::v1::CalibrationService::NewStub(
      grpc::CreateChannel((*server)->address(), grpc::InsecureChannelCredentials()));
  calib::v1::SubmitCalibrationRequest submit;
  submit.set_session_id(session);
  submit.set_display_name("held running");
  calib::v1::Job running;
  {
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", absl::StrCat("Bearer ", kToken));
    ASSERT_TRUE(stub->SubmitCalibration(&ctx, submit, &running).ok());
  }
  {
    std::unique_lock<std::mutex> lock(mu);
    ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(60), [&] { return reached; }));
  }
  const auto release_job = [&] {
    std::lock_guard<std::mutex> lock(mu);
    release = true;
    cv.notify_all();
  };

  const std::string base = (*server)->http_url();
  const std::string work = dir.path();
  const auto load = [&](const std::string& path) {
    absl::StatusOr<rt::PageLoad> page = rt::LoadUrl(
        absl::StrCat(base, path, absl::StrContains(path, '?') ? "&" : "?", "token=", kToken), work);
    EXPECT_TRUE(page.ok()) << page.status();
    if (!page.ok()) return rt::PageLoad{};
    EXPECT_TRUE(page->console.empty()) << path << ":\n" << absl::StrJoin(page->console, "\n");
    EXPECT_THAT(page->dom, Not(HasSubstr("401 Unauthorized"))) << path;
    return *page;
  };
  const std::string out_dir = CALIB_WEB_OUT_DIR;
  const auto shoot = [&](const std::string& path, const std::string& name, int height) {
    const std::string png = absl::StrCat(out_dir, "/", name);
    std::filesystem::remove(png);
    EXPECT_TRUE(rt::ScreenshotUrl(absl::StrCat(base, path, absl::StrContains(path, '?') ? "&" : "?",
                                               "token=", kToken),
                                  png, work, 1280, height)
                    .ok());
    EXPECT_TRUE(std::filesystem::exists(png) && std::filesystem::file_size(png) > 10000u) << png;
  };

  // Sessions: both, the hostile name as text (its onerror never ran).
  const rt::PageLoad sessions = load("/sessions");
  const std::string sessions_table = TableOf(sessions.dom, "sessions");
  EXPECT_EQ(Count(sessions_table, "<tr>"), 3);  // header + 2 sessions
  EXPECT_THAT(sessions_table, HasSubstr(session));
  EXPECT_THAT(sessions_table, HasSubstr("&lt;img src=x onerror="));
  EXPECT_THAT(sessions.dom, Not(HasSubstr("data-pwned")));

  // A session: its 65 captures (64 accepted scans + the rejected flat plate), 50 on the
  // first page (the default page size) with a link to the next, all with page_size=100.
  const rt::PageLoad first_page = load(absl::StrCat("/sessions/", session));
  EXPECT_EQ(Count(TableOf(first_page.dom, "captures"), "<tr>"), 51);
  EXPECT_THAT(first_page.dom, HasSubstr("Next page"));
  const rt::PageLoad captures = load(absl::StrCat("/sessions/", session, "?page_size=100"));
  EXPECT_THAT(captures.dom, Not(HasSubstr("Next page")));
  const std::string captures_table = TableOf(captures.dom, "captures");
  EXPECT_EQ(Count(captures_table, "<tr>") + Count(captures_table, "<tr class=\"rejected\">"), 66);
  EXPECT_EQ(Count(captures_table, "<tr class=\"rejected\">"), 1);
  EXPECT_EQ(Count(captures_table, "state-ACCEPTED"), served->accepted_scans);

  // Jobs: the running one's row was updated by the polling script from /api/jobs.
  const rt::PageLoad jobs = load("/jobs");
  const std::string jobs_table = TableOf(jobs.dom, "jobs");
  EXPECT_THAT(jobs_table,
              HasSubstr(absl::StrCat("data-job=\"", running.job_id(), "\" data-active=\"1\"")));
  EXPECT_THAT(jobs_table, HasSubstr("state state-RUNNING"));
  EXPECT_THAT(jobs_table, HasSubstr("(identifying)"));
  EXPECT_THAT(jobs.dom, HasSubstr("id=\"poll-status\" class=\"muted\">updated "));

  // The finished job: its figures, and its report with every chart drawn.
  const rt::PageLoad job = load(absl::StrCat("/jobs/", done_job));
  EXPECT_THAT(job.dom, HasSubstr("id=\"result\""));
  EXPECT_THAT(job.dom, HasSubstr("held-out poses"));
  const rt::PageLoad report = load(absl::StrCat("/jobs/", done_job, "/report"));
  EXPECT_THAT(report.dom, HasSubstr("data-charts-rendered=\"11\""));

  shoot("/sessions", "web-sessions.png", 500);
  shoot(absl::StrCat("/sessions/", session, "?page_size=12"), "web-session.png", 760);
  shoot("/jobs", "web-jobs.png", 500);

  release_job();
  (*server)->Shutdown(0);
}

}  // namespace
}  // namespace calib::server
