#include "server/stored_job.h"

#include <deque>
#include <optional>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/status_macros.h"
#include "calib/base/text.h"
#include "calib/report/report.h"
#include "calib/v1/capture.pb.h"
#include "calib/v1/robot.pb.h"
#include "calib/v1/session.pb.h"
#include "server/convert.h"
#include "server/validation.h"

namespace calib::server {

absl::StatusOr<calib::v1::CalibrationResult> LoadResult(storage::Store& store,
                                                        const std::string& job_id) {
  ASSIGN_OR_RETURN(const storage::ResultRecord r, store.GetResult(job_id));
  calib::v1::CalibrationResult result;
  if (!result.ParseFromString(r.result_data)) {
    return absl::DataLossError(
        absl::StrCat("stored result of job '", base::QuoteForMessage(job_id), "' is corrupt"));
  }
  return result;
}

absl::Status FillJob(storage::Store& store, const absl::StatusOr<storage::JobRecord>& job,
                     calib::v1::Job* out) {
  RETURN_IF_ERROR(job);
  const storage::JobRecord& rec = *job;
  if (rec.state != storage::JobState::kSucceeded) {
    JobToProto(rec, nullptr, out);
    return absl::OkStatus();
  }
  ASSIGN_OR_RETURN(const calib::v1::CalibrationResult result, LoadResult(store, rec.job_id));
  JobToProto(rec, &result, out);
  return absl::OkStatus();
}

namespace {

// Every capture of the session, by pose id (all pages of ListCaptures).
absl::StatusOr<std::deque<calib::v1::Capture>> AllCaptures(storage::Store& store,
                                                           const std::string& session_id) {
  std::deque<calib::v1::Capture> out;
  std::string token;
  do {
    ASSIGN_OR_RETURN(const storage::Page<storage::CaptureRecord> page,
                     store.ListCaptures(session_id, 1000, token));
    for (const storage::CaptureRecord& c : page.items) CaptureToProto(c, &out.emplace_back());
    token = page.next_page_token;
  } while (!token.empty());
  return out;
}

}  // namespace

absl::StatusOr<calib::v1::JobReport> RenderStoredJobReport(storage::Store& store,
                                                           const RobotRegistry& robots,
                                                           const std::string& job_id) {
  RETURN_IF_ERROR(RequireNonEmpty(job_id, "job_id"));
  ASSIGN_OR_RETURN(const storage::JobRecord rec, store.GetJob(job_id));
  if (!storage::IsTerminal(rec.state)) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "job '%s' is %s (stage '%s', iteration %d of %d): its report is written when it is "
        "done; wait for it (WatchJob, or `calibctl report %s --wait`)",
        rec.job_id, storage::JobStateName(rec.state), rec.stage, rec.iteration, rec.max_iterations,
        rec.job_id));
  }
  calib::v1::Job job;
  RETURN_IF_ERROR(FillJob(store, rec, &job));
  report::ReportInput in;
  in.job = &job;
  calib::v1::Session session;
  calib::v1::RobotModel robot;
  std::deque<calib::v1::Capture> captures;
  absl::StatusOr<storage::SessionRecord> srec = store.GetSession(rec.session_id);
  if (srec.ok()) {
    SessionToProto(*srec, &session);
    in.session = &session;
    ASSIGN_OR_RETURN(captures, AllCaptures(store, rec.session_id));
    for (const calib::v1::Capture& c : captures) in.captures.push_back(&c);
    absl::StatusOr<RegisteredModel> model = robots.Get(srec->robot_model);
    if (model.ok()) {
      ModelToProto(model->model, model->builtin, model->description, &robot);
      in.robot = &robot;
    }
  } else if (!absl::IsNotFound(srec.status())) {
    return srec.status();
  }
  ASSIGN_OR_RETURN(std::string html, report::RenderJobReport(in));
  calib::v1::JobReport out;
  out.set_job_id(rec.job_id);
  out.set_content_type(kReportContentType);
  out.set_content(std::move(html));
  out.set_file_name(absl::StrCat("report-", rec.job_id, ".html"));
  return out;
}

}  // namespace calib::server
