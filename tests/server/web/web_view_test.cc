// WebView over a real (in-memory SQLite) store: routes, paging through the store's
// tokens, status codes, the live-progress JSON and token authentication.
#include "server/web/web_view.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "calib/storage/store.h"
#include "server/auth/token_file.h"
#include "server/stored_job.h"
#include "tests/server/test_util.h"
#include "web_test_util.h"

namespace calib::server::web {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using testutil::WithoutTimes;

class WebViewTest : public ::testing::Test {
 protected:
  void SetUp() override {
    store_ = testutil::OpenStore(":memory:");
    ASSERT_NE(store_, nullptr);
    robots_ = std::make_unique<RobotRegistry>(store_.get());
    view_ = std::make_unique<WebView>(store_.get(), robots_.get(), nullptr);
  }

  std::string NewSession(const std::string& name) {
    return testutil::CreateRb5Session(*store_, name);
  }

  std::string NewJob(const std::string& session) {
    storage::JobRecord j;
    j.session_id = session;
    j.display_name = "job";
    return testutil::CreateJob(*store_, j);
  }

  WebResponse Get(const std::string& path, std::map<std::string, std::string> params = {}) {
    WebRequest r;
    r.path = path;
    r.params = std::move(params);
    return view_->Handle(r);
  }

  std::unique_ptr<storage::Store> store_;
  std::unique_ptr<RobotRegistry> robots_;
  std::unique_ptr<WebView> view_;
};

// The page_token of the page's "Next page" link, decoded; "" when there is none.
std::string NextToken(const std::string& html) {
  const size_t next = html.find("Next page");
  if (next == std::string::npos) return "";
  const size_t tok = html.rfind("page_token=", next);
  const size_t end = html.find('"', tok);
  const std::string encoded = html.substr(tok + 11, end - tok - 11);
  std::string out;
  for (size_t i = 0; i < encoded.size(); ++i) {
    if (encoded[i] == '%' && i + 2 < encoded.size()) {
      out += static_cast<char>(std::stoi(encoded.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += encoded[i];
    }
  }
  return out;
}

// Every session id linked from a sessions page.
std::vector<std::string> LinkedSessions(const std::string& html) {
  std::vector<std::string> out;
  for (size_t p = html.find("<td><a href=\"/sessions/"); p != std::string::npos;
       p = html.find("<td><a href=\"/sessions/", p + 1)) {
    const size_t start = p + 23;
    out.push_back(html.substr(start, html.find('"', start) - start));
  }
  return out;
}

TEST_F(WebViewTest, SessionsArePagedThroughTheStoreTokensWithoutGapsOrRepeats) {
  std::set<std::string> made;
  for (int i = 0; i < 7; ++i) made.insert(NewSession(absl::StrCat("cell ", i)));
  std::multiset<std::string> seen;
  std::string token;
  int pages = 0;
  do {
    const WebResponse r = Get("/sessions", {{"page_size", "3"}, {"page_token", token}});
    ASSERT_EQ(r.status, 200) << r.body;
    const std::vector<std::string> ids = LinkedSessions(r.body);
    EXPECT_LE(ids.size(), 3u);
    seen.insert(ids.begin(), ids.end());
    token = NextToken(r.body);
    ASSERT_LT(++pages, 10);
  } while (!token.empty());
  EXPECT_EQ(pages, 3);
  EXPECT_EQ(std::set<std::string>(seen.begin(), seen.end()), made);
  EXPECT_EQ(seen.size(), made.size());
}

TEST_F(WebViewTest, CapturesOfASessionArePaged) {
  const std::string s = NewSession("cell");
  for (int pose = 0; pose < 5; ++pose) {
    storage::CaptureRecord c;
    c.session_id = s;
    c.pose_id = pose;
    c.joints_deg = {0, 0, 0, 0, 0, 0};
    c.source = storage::CaptureSource::kMeasured;
    ASSERT_TRUE(store_->CreateCapture(c).ok());
  }
  WebResponse first = Get("/sessions/" + s, {{"page_size", "2"}});
  ASSERT_EQ(first.status, 200) << first.body;
  EXPECT_THAT(first.body, HasSubstr("<td class=\"num\">1</td><td>measured</td>"));
  EXPECT_THAT(first.body, Not(HasSubstr("<td class=\"num\">2</td><td>measured</td>")));
  const std::string token = NextToken(first.body);
  ASSERT_FALSE(token.empty());
  WebResponse second = Get("/sessions/" + s, {{"page_size", "2"}, {"page_token", token}});
  EXPECT_THAT(second.body, HasSubstr("<td class=\"num\">2</td><td>measured</td>"));
  EXPECT_THAT(second.body, HasSubstr("<td class=\"num\">3</td><td>measured</td>"));
  EXPECT_THAT(second.body, HasSubstr("5 accepted of 5"));
}

TEST_F(WebViewTest, BadRequestsGetPreciseStatuses) {
  EXPECT_EQ(Get("/sessions", {{"page_size", "0"}}).status, 400);
  EXPECT_EQ(Get("/sessions", {{"page_size", "1001"}}).status, 400);
  EXPECT_THAT(Get("/sessions", {{"page_size", "x<b>"}}).body,
              HasSubstr("page_size &#39;x&lt;b&gt;&#39; is not an integer in [1, 1000]"));
  EXPECT_EQ(Get("/sessions", {{"page_token", "garbage"}}).status, 400);
  EXPECT_EQ(Get("/sessions/s-404").status, 404);
  EXPECT_EQ(Get("/jobs/j-404").status, 404);
  EXPECT_EQ(Get("/jobs", {{"session", "s-404"}}).status, 404);
  EXPECT_EQ(Get("/nothing/here").status, 404);
  const WebResponse root = Get("/");
  EXPECT_EQ(root.status, 302);
  WebRequest post;
  post.method = "POST";
  post.path = "/sessions";
  const WebResponse r = view_->Handle(post);
  EXPECT_EQ(r.status, 405);
  EXPECT_THAT(r.headers,
              ::testing::Contains(std::make_pair(std::string("Allow"), std::string("GET, HEAD"))));
}

TEST_F(WebViewTest, ProgressJsonFollowsTheStoreAndTheReportWaitsForTheEnd) {
  const std::string s = NewSession("cell");
  const std::string done = NewJob(s);
  ASSERT_TRUE(store_->StartJob(done).ok());
  ASSERT_TRUE(store_
                  ->FinishJob(done, storage::JobState::kFailed,
                              absl::FailedPreconditionError("too few captures <b>"), std::nullopt)
                  .ok());
  const std::string running = NewJob(s);
  ASSERT_TRUE(store_->StartJob(running).ok());
  ASSERT_TRUE(store_->UpdateJobProgress(running, 7, 50, 0.125, "identifying").ok());

  WebResponse json = Get("/api/jobs", {{"session", s}});
  ASSERT_EQ(json.status, 200) << json.body;
  EXPECT_EQ(json.content_type, "application/json");
  nlohmann::json parsed = nlohmann::json::parse(json.body);
  ASSERT_EQ(parsed["jobs"].size(), 2u);
  EXPECT_EQ(parsed["jobs"][0]["job_id"], running);  // newest first
  EXPECT_EQ(parsed["jobs"][0]["iteration"], 7);
  EXPECT_EQ(parsed["jobs"][0]["rms_mm"], 0.125);
  EXPECT_EQ(parsed["jobs"][0]["done"], false);
  EXPECT_EQ(parsed["jobs"][1]["state"], "FAILED");

  ASSERT_TRUE(store_->UpdateJobProgress(running, 8, 50, 0.0625, "identifying").ok());
  parsed = nlohmann::json::parse(Get("/api/jobs/" + running).body);
  EXPECT_EQ(parsed["jobs"][0]["iteration"], 8);
  EXPECT_EQ(parsed["jobs"][0]["progress"], "iteration 8/50, RMS 0.0625 mm (identifying)");

  const WebResponse page = Get("/jobs", {{"session", s}});
  EXPECT_THAT(page.body, HasSubstr("data-poll=\"/api/jobs?session=" + s + "&amp;page_size=50\""));
  EXPECT_THAT(page.body, HasSubstr("iteration 8/50"));

  EXPECT_EQ(Get("/jobs/" + running + "/report").status, 409);
  // A finished job's report is the page GetJobReport returns.
  const WebResponse report = Get("/jobs/" + done + "/report");
  ASSERT_EQ(report.status, 200) << report.body;
  absl::StatusOr<calib::v1::JobReport> expected = RenderStoredJobReport(*store_, *robots_, done);
  ASSERT_TRUE(expected.ok()) << expected.status();
  EXPECT_EQ(WithoutTimes(report.body), WithoutTimes(expected->content()));
  EXPECT_EQ(report.content_type, expected->content_type());
  const WebResponse job_page = Get("/jobs/" + done);
  EXPECT_THAT(job_page.body, HasSubstr("FAILED_PRECONDITION: too few captures &lt;b&gt;"));
}

class WebViewAuthTest : public WebViewTest {
 protected:
  void SetUp() override {
    WebViewTest::SetUp();
    absl::StatusOr<auth::TokenSet> tokens =
        auth::ParseTokenYaml(testutil::TokensYaml({testutil::kEngineerToken, testutil::kCellToken,
                                                   testutil::kAdminToken}),
                             "test");
    ASSERT_TRUE(tokens.ok()) << tokens.status();
    authorizer_ =
        std::make_unique<auth::Authorizer>(*std::move(tokens), auth::DefaultOpenMethods());
    view_ = std::make_unique<WebView>(store_.get(), robots_.get(), authorizer_.get());
  }

  WebResponse As(std::optional<std::string> authorization, std::optional<std::string> cookie,
                 std::map<std::string, std::string> params = {}, bool tls = false) {
    WebRequest r;
    r.path = "/sessions";
    r.authorization = std::move(authorization);
    r.cookie = std::move(cookie);
    r.params = std::move(params);
    r.tls = tls;
    return view_->Handle(r);
  }

  std::unique_ptr<auth::Authorizer> authorizer_;
};

std::string HeaderOf(const WebResponse& r, const std::string& name) {
  for (const auto& [k, v] : r.headers) {
    if (k == name) return v;
  }
  return "";
}

TEST_F(WebViewAuthTest, NoOrUnknownTokenIs401AndACellTokenIs403) {
  const WebResponse none = As(std::nullopt, std::nullopt);
  EXPECT_EQ(none.status, 401);
  EXPECT_EQ(HeaderOf(none, "WWW-Authenticate"), "Bearer realm=\"calibd\"");
  EXPECT_EQ(As("Bearer wrong", std::nullopt).status, 401);
  EXPECT_EQ(As("Basic ZW5naW5lZXI=", std::nullopt).status, 401);
  EXPECT_EQ(As(std::nullopt, "calib_token=wrong").status, 401);
  const WebResponse cell = As("Bearer cell-secret-2", std::nullopt);
  EXPECT_EQ(cell.status, 403);
  EXPECT_THAT(cell.body, HasSubstr("token &#39;cell-07&#39; has role cell"));
  EXPECT_EQ(As(std::nullopt, std::nullopt, {{"token", "cell-secret-2"}}).status, 403);
  // Nothing of a token ever shows in a page.
  for (const WebResponse& r : {none, cell, As("Bearer wrong", std::nullopt)}) {
    EXPECT_THAT(r.body, Not(HasSubstr("secret")));
    EXPECT_THAT(r.body, Not(HasSubstr("wrong")));
  }
}

TEST_F(WebViewAuthTest, EngineerAndAdminTokensReadByHeaderOrCookie) {
  const WebResponse eng = As("Bearer engineer-secret-1", std::nullopt);
  EXPECT_EQ(eng.status, 200);
  EXPECT_EQ(eng.caller, "eng-1");
  EXPECT_EQ(As("bearer admin-secret-3", std::nullopt).status, 200);
  EXPECT_EQ(As(std::nullopt, "theme=dark; calib_token=engineer-secret-1").status, 200);
}

TEST_F(WebViewAuthTest, QueryTokenBecomesAnHttpOnlyCookieAndLeavesTheAddress) {
  WebResponse r =
      As(std::nullopt, std::nullopt, {{"token", "engineer-secret-1"}, {"page_size", "5"}});
  EXPECT_EQ(r.status, 303);
  EXPECT_EQ(HeaderOf(r, "Location"), "/sessions?page_size=5");
  EXPECT_EQ(HeaderOf(r, "Set-Cookie"),
            "calib_token=engineer-secret-1; Path=/; HttpOnly; SameSite=Strict");
  EXPECT_THAT(r.body, Not(HasSubstr("secret")));
  r = As(std::nullopt, std::nullopt, {{"token", "engineer-secret-1"}}, /*tls=*/true);
  EXPECT_THAT(HeaderOf(r, "Set-Cookie"), HasSubstr("; Secure"));
  EXPECT_EQ(As(std::nullopt, std::nullopt, {{"token", "wrong"}}).status, 401);
}

}  // namespace
}  // namespace calib::server::web
