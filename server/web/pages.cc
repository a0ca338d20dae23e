#include "server/web/pages.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/time/time.h"
#include "calib/report/html_escape.h"
#include "calib/v1/capture.pb.h"

namespace calib::server::web {
namespace {

using report::EscapeHtml;

constexpr char kStyle[] = R"css(
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:0;color:#1d2430;background:#f6f7f9}
header{background:#1d3557;color:#fff;padding:.6rem 1.2rem;display:flex;gap:1.5rem;align-items:baseline}
header a{color:#fff;text-decoration:none;font-weight:600}
td a{white-space:nowrap}
header .brand{font-size:1.1rem;margin-right:1rem}
main{padding:1rem 1.2rem;max-width:1400px}
h1{font-size:1.35rem;margin:.2rem 0 1rem}
h2{font-size:1.1rem;margin:1.4rem 0 .5rem}
table{border-collapse:collapse;background:#fff;font-size:.9rem}
th,td{border:1px solid #d5d9e0;padding:.3rem .55rem;text-align:left;vertical-align:top}
th{background:#e9edf3}
td.num{text-align:right;font-variant-numeric:tabular-nums}
tr.rejected td{background:#fff1f0}
.state{font-weight:600}
.state-SUCCEEDED,.state-ACCEPTED{color:#1a7f37}
.state-FAILED,.state-REJECTED{color:#c62828}
.state-CANCELLED{color:#8a6d00}
.state-RUNNING,.state-QUEUED{color:#1d4ed8}
dl{display:grid;grid-template-columns:max-content auto;gap:.25rem 1rem;background:#fff;padding:.7rem 1rem;border:1px solid #d5d9e0;max-width:900px}
dt{font-weight:600}
dd{margin:0;overflow-wrap:anywhere}
nav.paging{margin:.7rem 0;display:flex;gap:1rem}
.muted{color:#5b6473}
.error{background:#fff1f0;border:1px solid #f3b0ab;padding:.7rem 1rem;max-width:900px;overflow-wrap:anywhere}
)css";

// Polls the table's data-poll URL every 2 s while one of its rows is active (a QUEUED or
// RUNNING job) and updates the rows' state and progress cells (textContent: no markup).
constexpr char kPollScript[] = R"js(
(function () {
  var table = document.querySelector('table[data-poll]');
  var status = document.getElementById('poll-status');
  if (!table) return;
  function active() { return table.querySelector('tr[data-active="1"]') !== null; }
  function update(jobs) {
    jobs.forEach(function (j) {
      var rows = table.querySelectorAll('tr[data-job]');
      for (var i = 0; i < rows.length; i++) {
        var row = rows[i];
        if (row.getAttribute('data-job') !== j.job_id) continue;
        var state = row.querySelector('.state');
        state.textContent = j.state;
        state.className = 'state state-' + j.state;
        row.querySelector('.progress').textContent = j.progress;
        row.setAttribute('data-active', j.done ? '0' : '1');
      }
    });
  }
  function poll() {
    if (!active()) { if (status) status.textContent = 'every job shown is done'; return; }
    fetch(table.getAttribute('data-poll'), {credentials: 'same-origin', cache: 'no-store'})
      .then(function (r) {
        if (!r.ok) throw new Error('HTTP ' + r.status);
        return r.json();
      })
      .then(function (d) {
        update(d.jobs);
        if (status) status.textContent = 'updated ' + new Date().toLocaleTimeString();
        setTimeout(poll, 2000);
      })
      .catch(function (e) {
        if (status) status.textContent = 'live updates stopped: ' + e.message + ' (reload the page)';
      });
  }
  if (active()) {
    if (status) status.textContent = 'live: updates every 2 s';
    setTimeout(poll, 2000);
  }
})();
)js";

std::string Layout(absl::string_view title, absl::string_view body_html,
                   bool with_poll_script = false) {
  return absl::StrCat(
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
      "<title>",
      EscapeHtml(title), " - calibd</title><style>", kStyle,
      "</style></head><body><header><span class=\"brand\">calibd</span>"
      "<a href=\"/sessions\">Sessions</a><a href=\"/jobs\">Jobs</a></header><main>",
      body_html, "</main>",
      with_poll_script ? absl::StrCat("<script>", kPollScript, "</script>") : "",
      "</body></html>\n");
}

std::string A(const std::string& href, absl::string_view text_html) {
  return absl::StrCat("<a href=\"", EscapeHtml(href), "\">", text_html, "</a>");
}

std::string SessionHref(const std::string& id) { return absl::StrCat("/sessions/", UrlEncode(id)); }
std::string JobHref(const std::string& id) { return absl::StrCat("/jobs/", UrlEncode(id)); }

std::string Num(double v, int decimals) {
  if (!std::isfinite(v)) return "n/a";
  return absl::StrFormat("%.*f", decimals, v);
}

std::string StateCell(absl::string_view state) {
  return absl::StrCat("<td class=\"state state-", EscapeHtml(state), "\">", EscapeHtml(state),
                      "</td>");
}

// The note in place of an empty table: "No jobs yet." (first page) or "No jobs on this
// page." (a later page, e.g. after the last item was deleted).
std::string NothingListed(absl::string_view noun, const Paging& paging) {
  return absl::StrCat("<p class=\"muted\">No ", noun,
                      paging.page_token.empty() ? " yet." : " on this page.", "</p>");
}

// `rows` (each "<tr>...</tr>") after `table_open` ("<table ...><thead>...</thead><tbody>"),
// or the NothingListed note for `noun` when there are none.
std::string ListTable(absl::string_view noun, const Paging& paging, absl::string_view table_open,
                      const std::vector<std::string>& rows) {
  if (rows.empty()) return NothingListed(noun, paging);
  return absl::StrCat(table_open, absl::StrJoin(rows, ""), "</tbody></table>");
}

std::string PagingNav(const Paging& p, int shown) {
  std::string out = "<nav class=\"paging\">";
  absl::StrAppend(&out, "<span class=\"muted\">", shown, " shown (", p.page_size,
                  " per page)</span>");
  auto with = [&](const std::string& token) {
    std::vector<std::pair<std::string, std::string>> params = p.params;
    params.emplace_back("page_size", absl::StrCat(p.page_size));
    params.emplace_back("page_token", token);
    return Link(p.path, params);
  };
  if (!p.page_token.empty()) absl::StrAppend(&out, A(with(""), "&laquo; First page"));
  if (!p.next_page_token.empty()) {
    absl::StrAppend(&out, A(with(p.next_page_token), "Next page &raquo;"));
  }
  absl::StrAppend(&out, "</nav>");
  return out;
}

std::string KeyValues(const std::vector<std::pair<std::string, std::string>>& items_html) {
  std::string out = "<dl>";
  for (const auto& [k, v] : items_html)
    absl::StrAppend(&out, "<dt>", EscapeHtml(k), "</dt><dd>", v, "</dd>");
  absl::StrAppend(&out, "</dl>");
  return out;
}

const char* CaptureStateName(storage::CaptureState s) {
  return s == storage::CaptureState::kAccepted ? "ACCEPTED" : "REJECTED";
}

const char* HttpReason(int status) {
  switch (status) {
    case 400:
      return "Bad Request";
    case 401:
      return "Unauthorized";
    case 403:
      return "Forbidden";
    case 404:
      return "Not Found";
    case 405:
      return "Method Not Allowed";
    case 409:
      return "Conflict";
    case 503:
      return "Service Unavailable";
    default:
      return status >= 500 ? "Internal Server Error" : "Error";
  }
}

std::string JobRow(const storage::JobRecord& j, bool with_session) {
  const char* state = storage::JobStateName(j.state);
  std::string row = absl::StrCat("<tr data-job=\"", EscapeHtml(j.job_id), "\" data-active=\"",
                                 storage::IsTerminal(j.state) ? "0" : "1", "\">");
  absl::StrAppend(&row, "<td>", A(JobHref(j.job_id), EscapeHtml(j.job_id)), "</td>");
  if (with_session) {
    absl::StrAppend(&row, "<td>", A(SessionHref(j.session_id), EscapeHtml(j.session_id)), "</td>");
  }
  absl::StrAppend(&row, "<td>", EscapeHtml(j.display_name), "</td>", StateCell(state),
                  "<td class=\"progress\">", EscapeHtml(ProgressText(j)), "</td><td class=\"num\">",
                  j.capture_count, "</td><td>", FormatTimeMs(j.create_time_ms), "</td><td>",
                  FormatTimeMs(j.end_time_ms), "</td></tr>");
  return row;
}

constexpr char kJobHeader[] =
    "<th>state</th><th>progress</th><th>captures</th><th>created</th><th>ended</th>";

}  // namespace

std::string UrlEncode(absl::string_view text) {
  std::string out;
  for (unsigned char c : text) {
    if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' ||
        c == '.' || c == '_' || c == '~') {
      out += static_cast<char>(c);
    } else {
      absl::StrAppendFormat(&out, "%%%02X", c);
    }
  }
  return out;
}

std::string Link(absl::string_view path,
                 const std::vector<std::pair<std::string, std::string>>& params) {
  std::string out(path);
  char sep = '?';
  for (const auto& [name, value] : params) {
    if (value.empty()) continue;
    absl::StrAppend(&out, std::string(1, sep), UrlEncode(name), "=", UrlEncode(value));
    sep = '&';
  }
  return out;
}

std::string FormatTimeMs(int64_t ms) {
  if (ms == 0) return "-";
  return absl::FormatTime("%Y-%m-%d %H:%M:%S UTC", absl::FromUnixMillis(ms), absl::UTCTimeZone());
}

std::string ProgressText(const storage::JobRecord& job) {
  if (job.iteration > 0) {
    std::string out = absl::StrCat("iteration ", job.iteration);
    if (job.max_iterations > 0) absl::StrAppend(&out, "/", job.max_iterations);
    absl::StrAppend(&out, ", RMS ", absl::StrFormat("%.4g", job.rms_mm), " mm");
    if (!job.stage.empty()) absl::StrAppend(&out, " (", job.stage, ")");
    return out;
  }
  if (!job.stage.empty()) return job.stage;
  return storage::IsTerminal(job.state) ? "-" : "waiting";
}

std::string RenderSessionsPage(const std::vector<storage::SessionRecord>& sessions,
                               const Paging& paging) {
  std::string body = "<h1>Sessions</h1>";
  std::vector<std::string> rows;
  for (const storage::SessionRecord& s : sessions) {
    rows.push_back(absl::StrCat(
        "<tr><td>", A(SessionHref(s.session_id), EscapeHtml(s.session_id)), "</td><td>",
        EscapeHtml(s.display_name), "</td><td>", EscapeHtml(s.robot_model),
        "</td><td class=\"num\">", s.accepted_capture_count, " / ", s.capture_count, "</td><td>",
        EscapeHtml(s.owner), "</td><td>", FormatTimeMs(s.create_time_ms), "</td><td>",
        A(Link("/jobs", {{"session", s.session_id}}), "jobs"), "</td></tr>"));
  }
  absl::StrAppend(
      &body,
      ListTable("sessions", paging,
                "<table id=\"sessions\"><thead><tr><th>session</th><th>name</th><th>robot "
                "model</th><th>captures (accepted / all)</th><th>owner</th><th>created</th>"
                "<th>jobs</th></tr></thead><tbody>",
                rows),
      PagingNav(paging, static_cast<int>(sessions.size())));
  return Layout("Sessions", body);
}

std::string RenderSessionPage(const storage::SessionRecord& s,
                              const std::vector<storage::CaptureRecord>& captures,
                              const Paging& paging) {
  std::string body = absl::StrCat("<h1>Session ", EscapeHtml(s.session_id), "</h1>");
  absl::StrAppend(
      &body,
      KeyValues(
          {{"name", EscapeHtml(s.display_name)},
           {"robot model", EscapeHtml(s.robot_model)},
           {"joints", absl::StrCat(s.joint_count)},
           {"jig leg length", absl::StrCat(Num(s.jig_leg_length_mm, 3), " mm")},
           {"owner",
            s.owner.empty() ? "<span class=\"muted\">(no token)</span>" : EscapeHtml(s.owner)},
           {"created", FormatTimeMs(s.create_time_ms)},
           {"captures", absl::StrCat(s.accepted_capture_count, " accepted of ", s.capture_count)},
           {"jobs", A(Link("/jobs", {{"session", s.session_id}}), "jobs of this session")}}));
  absl::StrAppend(&body, "<h2>Captures</h2>");
  std::vector<std::string> rows;
  for (const storage::CaptureRecord& c : captures) {
    std::string& row = rows.emplace_back();
    const bool accepted = c.state == storage::CaptureState::kAccepted;
    std::string rms = "-";
    if (c.source == storage::CaptureSource::kScan && !c.feature_data.empty()) {
      calib::v1::FeatureResult feature;
      if (feature.ParseFromString(c.feature_data)) rms = Num(feature.rms_residual_mm(), 4);
    }
    absl::StrAppend(&row, "<tr", accepted ? "" : " class=\"rejected\"", "><td class=\"num\">",
                    c.pose_id, "</td><td>",
                    c.source == storage::CaptureSource::kScan ? "scan" : "measured", "</td>",
                    StateCell(CaptureStateName(c.state)));
    for (int k = 0; k < 3; ++k) {
      absl::StrAppend(&row, "<td class=\"num\">", accepted ? Num(c.apex_mm[k], 4) : "-", "</td>");
    }
    absl::StrAppend(&row, "<td class=\"num\">", rms, "</td><td class=\"num\">", c.point_count,
                    "</td><td>", EscapeHtml(c.rejection_reason), "</td></tr>");
  }
  absl::StrAppend(
      &body,
      ListTable("captures", paging,
                "<table id=\"captures\"><thead><tr><th>pose</th><th>source</th><th>state</th>"
                "<th>apex x (mm)</th><th>apex y (mm)</th><th>apex z (mm)</th><th>fit RMS "
                "(mm)</th><th>points</th><th>rejection reason</th></tr></thead><tbody>",
                rows),
      PagingNav(paging, static_cast<int>(captures.size())));
  return Layout(absl::StrCat("Session ", s.session_id), body);
}

std::string RenderJobsPage(const std::vector<storage::JobRecord>& jobs,
                           const std::string& session_id, const Paging& paging,
                           const std::string& poll_url) {
  std::string body =
      session_id.empty()
          ? std::string("<h1>Jobs</h1>")
          : absl::StrCat("<h1>Jobs of session ", A(SessionHref(session_id), EscapeHtml(session_id)),
                         "</h1>");
  std::vector<std::string> rows;
  for (const storage::JobRecord& j : jobs) rows.push_back(JobRow(j, true));
  absl::StrAppend(
      &body,
      ListTable("jobs", paging,
                absl::StrCat("<p id=\"poll-status\" class=\"muted\"></p><table id=\"jobs\" "
                             "data-poll=\"",
                             EscapeHtml(poll_url),
                             "\"><thead><tr><th>job</th><th>session</th><th>name</th>", kJobHeader,
                             "</tr></thead><tbody>"),
                rows),
      PagingNav(paging, static_cast<int>(jobs.size())));
  return Layout("Jobs", body, /*with_poll_script=*/!jobs.empty());
}

std::string RenderJobPage(const storage::JobRecord& j, const calib::v1::CalibrationResult* result,
                          absl::string_view result_problem, const std::string& poll_url) {
  std::string body = absl::StrCat("<h1>Job ", EscapeHtml(j.job_id), "</h1>");
  absl::StrAppend(&body, "<p id=\"poll-status\" class=\"muted\"></p><table id=\"job\" data-poll=\"",
                  EscapeHtml(poll_url), "\"><thead><tr><th>job</th><th>name</th>", kJobHeader,
                  "</tr></thead><tbody>", JobRow(j, false), "</tbody></table>");
  std::vector<std::pair<std::string, std::string>> items = {
      {"session", A(SessionHref(j.session_id), EscapeHtml(j.session_id))},
      {"attempt", absl::StrCat(j.attempt)},
      {"started", FormatTimeMs(j.start_time_ms)},
  };
  if (j.cancel_requested && !storage::IsTerminal(j.state)) {
    items.emplace_back("cancel", "requested");
  }
  if (storage::IsTerminal(j.state)) {
    items.emplace_back("report", A(absl::StrCat(JobHref(j.job_id), "/report"), "HTML report"));
  } else {
    items.emplace_back("report", "<span class=\"muted\">when the job is done</span>");
  }
  absl::StrAppend(&body, "<h2>Details</h2>", KeyValues(items));
  if (j.state == storage::JobState::kFailed || j.state == storage::JobState::kCancelled) {
    absl::StrAppend(
        &body, "<h2>Error</h2><div class=\"error\" id=\"job-error\">",
        EscapeHtml(absl::StatusCodeToString(static_cast<absl::StatusCode>(j.error_code))), ": ",
        EscapeHtml(j.error_message), "</div>");
  }
  if (result != nullptr) {
    const calib::v1::ValidationStats& st = result->stats();
    int identified = 0;
    for (const calib::v1::ParameterReport& p : result->parameters()) identified += p.identified();
    absl::StrAppend(&body, "<h2>Result</h2>",
                    "<table id=\"result\"><thead><tr><th>distance error</th><th>poses</th>"
                    "<th>RMS before (mm)</th><th>RMS after (mm)</th><th>max after (mm)</th></tr>"
                    "</thead><tbody>");
    const auto stats_row = [&](const char* name, const calib::v1::ErrorStats& before,
                               const calib::v1::ErrorStats& after) {
      absl::StrAppend(&body, "<tr><td>", name, "</td><td class=\"num\">", after.count(),
                      "</td><td class=\"num\">", Num(before.rms_mm(), 4), "</td><td class=\"num\">",
                      Num(after.rms_mm(), 4), "</td><td class=\"num\">", Num(after.max_abs_mm(), 4),
                      "</td></tr>");
    };
    stats_row("training poses", st.train_before(), st.train_after());
    if (st.test_after().count() > 0) stats_row("held-out poses", st.test_before(), st.test_after());
    absl::StrAppend(&body, "</tbody></table>",
                    KeyValues({{"robot", EscapeHtml(result->robot_name())},
                               {"identified parameters",
                                absl::StrCat(identified, " of ", result->parameters_size())},
                               {"converged", result->converged() ? "yes" : "no"},
                               {"iterations", absl::StrCat(result->iterations())},
                               {"termination", EscapeHtml(result->termination_reason())}}));
  } else if (!result_problem.empty()) {
    absl::StrAppend(&body, "<h2>Result</h2><div class=\"error\">", EscapeHtml(result_problem),
                    "</div>");
  }
  return Layout(absl::StrCat("Job ", j.job_id), body, /*with_poll_script=*/true);
}

std::string RenderErrorPage(int http_status, absl::string_view message) {
  const std::string title = absl::StrCat(http_status, " ", HttpReason(http_status));
  return Layout(title,
                absl::StrCat("<h1>", EscapeHtml(title), "</h1><div class=\"error\" id=\"message\">",
                             EscapeHtml(message), "</div>"));
}

std::string JobsJson(const std::vector<storage::JobRecord>& jobs,
                     const std::string& next_page_token) {
  nlohmann::json list = nlohmann::json::array();
  for (const storage::JobRecord& j : jobs) {
    list.push_back({{"job_id", j.job_id},
                    {"session_id", j.session_id},
                    {"state", storage::JobStateName(j.state)},
                    {"done", storage::IsTerminal(j.state)},
                    {"iteration", j.iteration},
                    {"max_iterations", j.max_iterations},
                    {"rms_mm", j.rms_mm},
                    {"stage", j.stage},
                    {"progress", ProgressText(j)}});
  }
  nlohmann::json out = {{"jobs", list}, {"next_page_token", next_page_token}};
  return out.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace calib::server::web
