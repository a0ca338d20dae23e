#include "server/web/web_view.h"

#include <string>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "calib/base/text.h"
#include "server/stored_job.h"
#include "server/web/pages.h"

namespace calib::server::web {
namespace {

WebResponse Error(int status, absl::string_view message) {
  WebResponse r;
  r.status = status;
  r.body = RenderErrorPage(status, message);
  return r;
}

WebResponse ErrorOf(const absl::Status& s) {
  return Error(HttpStatusOf(s.code()),
               absl::StrCat(absl::StatusCodeToString(s.code()), ": ", s.message()));
}

WebResponse Html(std::string body) {
  WebResponse r;
  r.body = std::move(body);
  return r;
}

// The value of cookie `name` in a Cookie header, or "".
std::string CookieValue(absl::string_view header, absl::string_view name) {
  for (absl::string_view part : absl::StrSplit(header, ';')) {
    part = absl::StripAsciiWhitespace(part);
    if (absl::ConsumePrefix(&part, name) && absl::ConsumePrefix(&part, "=")) {
      return std::string(part);
    }
  }
  return "";
}

// Characters a token may have to be carried in a cookie (RFC 6265 cookie-octets without
// the quoting cases); others must use the Authorization header.
bool CookieSafe(absl::string_view token) {
  for (char c : token) {
    if (!(absl::ascii_isalnum(c) || c == '-' || c == '.' || c == '_' || c == '~' || c == '+' ||
          c == '/' || c == '=')) {
      return false;
    }
  }
  return !token.empty();
}

// page_size and page_token of a listing request; InvalidArgument for a bad page_size.
absl::StatusOr<Paging> PagingOf(const WebRequest& req, std::string path) {
  Paging p;
  p.path = std::move(path);
  p.page_size = kDefaultPageSize;
  if (auto it = req.params.find("page_size"); it != req.params.end() && !it->second.empty()) {
    if (!absl::SimpleAtoi(it->second, &p.page_size) || p.page_size < 1 ||
        p.page_size > kMaxPageSize) {
      return absl::InvalidArgumentError(
          absl::StrCat("page_size '", base::QuoteForMessage(it->second),
                       "' is not an integer in [1, ", kMaxPageSize, "]"));
    }
  }
  if (auto it = req.params.find("page_token"); it != req.params.end()) p.page_token = it->second;
  return p;
}

std::string Param(const WebRequest& req, const std::string& name) {
  auto it = req.params.find(name);
  return it == req.params.end() ? "" : it->second;
}

}  // namespace

int HttpStatusOf(absl::StatusCode code) {
  // google.rpc.Code's HTTP mapping (google/rpc/code.proto) for the codes the view answers
  // with, except FAILED_PRECONDITION: 409 here (not 400), like every refusal that depends on
  // the stored state rather than on the request.
  static constexpr std::pair<absl::StatusCode, int> kHttpStatus[] = {
      {absl::StatusCode::kOk, 200},
      {absl::StatusCode::kInvalidArgument, 400},
      {absl::StatusCode::kOutOfRange, 400},
      {absl::StatusCode::kUnauthenticated, 401},
      {absl::StatusCode::kPermissionDenied, 403},
      {absl::StatusCode::kNotFound, 404},
      {absl::StatusCode::kFailedPrecondition, 409},
      {absl::StatusCode::kAlreadyExists, 409},
      {absl::StatusCode::kAborted, 409},
      {absl::StatusCode::kResourceExhausted, 429},
      {absl::StatusCode::kUnavailable, 503},
  };
  for (const auto& [grpc_code, http] : kHttpStatus) {
    if (grpc_code == code) return http;
  }
  return 500;
}

WebView::WebView(storage::Store* store, const RobotRegistry* robots,
                 const auth::Authorizer* authorizer)
    : store_(store), robots_(robots), authorizer_(authorizer) {}

WebResponse WebView::Handle(const WebRequest& req) const {
  if (req.method != "GET" && req.method != "HEAD") {
    WebResponse r =
        Error(405, absl::StrCat("the web view is read-only: ", base::QuoteForMessage(req.method),
                                " is not allowed (GET only)"));
    r.headers.emplace_back("Allow", "GET, HEAD");
    return r;
  }

  // --- Authentication ---------------------------------------------------------------
  std::string caller;
  if (authorizer_ != nullptr && authorizer_->enabled()) {
    const auto refuse = [](int status, absl::string_view message) {
      WebResponse r = Error(status, message);
      if (status == 401) r.headers.emplace_back("WWW-Authenticate", "Bearer realm=\"calibd\"");
      return r;
    };
    const auto it = req.params.find("token");
    std::optional<std::string> authorization = req.authorization;
    const bool from_query = it != req.params.end();
    if (from_query) {
      authorization = absl::StrCat("Bearer ", it->second);
    } else if (!authorization.has_value() && req.cookie.has_value()) {
      const std::string token = CookieValue(*req.cookie, kTokenCookie);
      if (!token.empty()) authorization = absl::StrCat("Bearer ", token);
    }
    if (!authorization.has_value()) {
      return refuse(401,
                    "the web view needs a token: send 'Authorization: Bearer TOKEN', or open "
                    "this page once with ?token=TOKEN in a browser (it sets a cookie)");
    }
    const std::optional<auth::Caller> known = authorizer_->Identify(*authorization);
    if (!known.has_value()) {
      return refuse(401,
                    "the token is not 'Bearer TOKEN' or not known to this server: check it "
                    "against the server's --auth-tokens file");
    }
    if (known->role < kMinRole) {
      WebResponse r = refuse(403, absl::StrCat("token '", base::QuoteForMessage(known->name),
                                               "' has role ", auth::RoleName(known->role),
                                               "; the web view shows every session and needs role ",
                                               auth::RoleName(kMinRole), " or above"));
      r.caller = known->name;
      return r;
    }
    caller = known->name;
    if (from_query) {
      if (!CookieSafe(it->second)) {
        WebResponse r = refuse(400,
                               "this token has characters a cookie cannot carry: send it as "
                               "'Authorization: Bearer TOKEN' instead of ?token=");
        r.caller = caller;
        return r;
      }
      // Into a cookie, and out of the address bar (and the browser's history).
      std::vector<std::pair<std::string, std::string>> rest;
      for (const auto& [k, v] : req.params) {
        if (k != "token") rest.emplace_back(k, v);
      }
      WebResponse r;
      r.status = 303;
      r.caller = caller;
      r.headers.emplace_back("Location", Link(req.path.empty() ? "/" : req.path, rest));
      r.headers.emplace_back("Set-Cookie", absl::StrCat(kTokenCookie, "=", it->second,
                                                        "; Path=/; HttpOnly; SameSite=Strict",
                                                        req.tls ? "; Secure" : ""));
      r.body = RenderErrorPage(303, "token accepted: continue to the page");
      return r;
    }
  }

  WebResponse r = [&]() -> WebResponse {
    std::vector<std::string> parts =
        absl::StrSplit(absl::StripPrefix(req.path, "/"), '/', absl::SkipEmpty());
    if (parts.empty()) {
      WebResponse redirect;
      redirect.status = 302;
      redirect.headers.emplace_back("Location", "/sessions");
      redirect.body = RenderErrorPage(302, "see /sessions");
      return redirect;
    }
    const bool api = parts[0] == "api";
    if (api) parts.erase(parts.begin());
    if (!api && parts[0] == "sessions" && parts.size() == 1) {
      absl::StatusOr<Paging> paging = PagingOf(req, "/sessions");
      if (!paging.ok()) return ErrorOf(paging.status());
      absl::StatusOr<storage::Page<storage::SessionRecord>> page =
          store_->ListSessions(paging->page_size, paging->page_token);
      if (!page.ok()) return ErrorOf(page.status());
      paging->next_page_token = page->next_page_token;
      return Html(RenderSessionsPage(page->items, *paging));
    }
    if (!api && parts[0] == "sessions" && parts.size() == 2) {
      absl::StatusOr<storage::SessionRecord> session = store_->GetSession(parts[1]);
      if (!session.ok()) return ErrorOf(session.status());
      absl::StatusOr<Paging> paging =
          PagingOf(req, absl::StrCat("/sessions/", UrlEncode(parts[1])));
      if (!paging.ok()) return ErrorOf(paging.status());
      absl::StatusOr<storage::Page<storage::CaptureRecord>> page =
          store_->ListCaptures(parts[1], paging->page_size, paging->page_token);
      if (!page.ok()) return ErrorOf(page.status());
      paging->next_page_token = page->next_page_token;
      return Html(RenderSessionPage(*session, page->items, *paging));
    }
    if (parts[0] == "jobs" && parts.size() == 1) {
      const std::string session = Param(req, "session");
      absl::StatusOr<Paging> paging = PagingOf(req, "/jobs");
      if (!paging.ok()) return ErrorOf(paging.status());
      paging->params.emplace_back("session", session);
      absl::StatusOr<storage::Page<storage::JobRecord>> page =
          store_->ListJobs(session, paging->page_size, paging->page_token);
      if (!page.ok()) return ErrorOf(page.status());
      paging->next_page_token = page->next_page_token;
      if (api) {
        WebResponse json;
        json.content_type = "application/json";
        json.body = JobsJson(page->items, page->next_page_token);
        return json;
      }
      const std::string poll = Link("/api/jobs", {{"session", session},
                                                  {"page_size", absl::StrCat(paging->page_size)},
                                                  {"page_token", paging->page_token}});
      return Html(RenderJobsPage(page->items, session, *paging, poll));
    }
    if (parts[0] == "jobs" && parts.size() == 2) {
      absl::StatusOr<storage::JobRecord> job = store_->GetJob(parts[1]);
      if (!job.ok()) return ErrorOf(job.status());
      if (api) {
        WebResponse json;
        json.content_type = "application/json";
        json.body = JobsJson({*job}, "");
        return json;
      }
      std::optional<calib::v1::CalibrationResult> result;
      std::string problem;
      if (job->state == storage::JobState::kSucceeded) {
        absl::StatusOr<calib::v1::CalibrationResult> loaded = LoadResult(*store_, job->job_id);
        if (loaded.ok()) {
          result = std::move(*loaded);
        } else {
          problem = absl::StrCat("the stored result cannot be shown: ", loaded.status().ToString());
        }
      }
      return Html(RenderJobPage(*job, result ? &*result : nullptr, problem,
                                absl::StrCat("/api/jobs/", UrlEncode(job->job_id))));
    }
    if (!api && parts[0] == "jobs" && parts.size() == 3 && parts[2] == "report") {
      absl::StatusOr<calib::v1::JobReport> report =
          RenderStoredJobReport(*store_, *robots_, parts[1]);
      if (!report.ok()) return ErrorOf(report.status());
      WebResponse page;
      page.content_type = report->content_type();
      page.body = report->content();
      return page;
    }
    return Error(404, absl::StrCat("no page '", base::QuoteForMessage(req.path),
                                   "': the web view has /sessions, /sessions/ID, /jobs, /jobs/ID "
                                   "and /jobs/ID/report"));
  }();
  r.caller = caller;
  return r;
}

}  // namespace calib::server::web
