#include "server/calibration_service.h"

#include <cmath>
#include <cstdint>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/time.h"
#include "calib/base/grpc_status.h"
#include "calib/base/status_macros.h"
#include "server/convert.h"
#include "server/validation.h"

namespace calib::server {
namespace {

// The stored result of a SUCCEEDED job. DataLoss when it does not parse.
absl::StatusOr<calib::v1::CalibrationResult> LoadResult(storage::Store& store,
                                                        const std::string& job_id) {
  ASSIGN_OR_RETURN(const storage::ResultRecord r, store.GetResult(job_id));
  calib::v1::CalibrationResult result;
  if (!result.ParseFromString(r.result_data)) {
    return absl::DataLossError(absl::StrCat("stored result of job '", job_id, "' is corrupt"));
  }
  return result;
}

// The job as the API's Job, with its result when it succeeded.
absl::Status FillJob(storage::Store& store, const storage::JobRecord& rec, calib::v1::Job* out) {
  if (rec.state != storage::JobState::kSucceeded) {
    JobToProto(rec, nullptr, out);
    return absl::OkStatus();
  }
  ASSIGN_OR_RETURN(const calib::v1::CalibrationResult result, LoadResult(store, rec.job_id));
  JobToProto(rec, &result, out);
  return absl::OkStatus();
}

}  // namespace

grpc::Status CalibrationServiceImpl::SubmitCalibration(
    grpc::ServerContext*, const calib::v1::SubmitCalibrationRequest* req, calib::v1::Job* resp) {
  return base::ToGrpcStatus([&]() -> absl::Status {
    ASSIGN_OR_RETURN(const storage::SessionRecord session,
                     LoadSession(*ctx_->store, req->session_id()));
    ASSIGN_OR_RETURN(const calibration::CalibrationOptions options, OptionsFromProto(*req));
    if (!std::isfinite(req->deadline_seconds()) || req->deadline_seconds() < 0) {
      return absl::InvalidArgumentError(
          absl::StrFormat("deadline_seconds %g must be >= 0 (0 = server default %g s)",
                          req->deadline_seconds(), ctx_->config.job_timeout_seconds));
    }
    if (ctx_->runner->shutting_down()) {
      return absl::UnavailableError("the server is shutting down: submit again after it restarts");
    }
    if (session.accepted_capture_count < kMinCapturesForCalibration) {
      return absl::FailedPreconditionError(absl::StrFormat(
          "session '%s' has %d accepted captures (%d rejected); calibration "
          "needs at least %d (the paper uses 64): upload more poses",
          session.session_id, session.accepted_capture_count,
          session.capture_count - session.accepted_capture_count, kMinCapturesForCalibration));
    }
    storage::JobRecord rec;
    rec.session_id = req->session_id();
    rec.display_name = req->display_name();
    rec.capture_count = session.accepted_capture_count;
    rec.max_iterations = options.max_iterations;
    rec.stage = "queued";
    req->SerializeToString(&rec.request_data);
    ASSIGN_OR_RETURN(const storage::JobRecord job, ctx_->store->CreateJob(rec));
    ctx_->runner->Enqueue(job.job_id);
    JobToProto(job, nullptr, resp);
    return absl::OkStatus();
  }());
}

grpc::Status CalibrationServiceImpl::GetJob(grpc::ServerContext*,
                                            const calib::v1::GetJobRequest* req,
                                            calib::v1::Job* resp) {
  return base::ToGrpcStatus([&]() -> absl::Status {
    RETURN_IF_ERROR(RequireNonEmpty(req->job_id(), "job_id"));
    ASSIGN_OR_RETURN(const storage::JobRecord job, ctx_->store->GetJob(req->job_id()));
    return FillJob(*ctx_->store, job, resp);
  }());
}

grpc::Status CalibrationServiceImpl::ListJobs(grpc::ServerContext*,
                                              const calib::v1::ListJobsRequest* req,
                                              calib::v1::ListJobsResponse* resp) {
  return base::ToGrpcStatus([&]() -> absl::Status {
    ASSIGN_OR_RETURN(const int size, PageSize(req->page_size(), 50));
    ASSIGN_OR_RETURN(const storage::Page<storage::JobRecord> page,
                     ctx_->store->ListJobs(req->session_id(), size, req->page_token()));
    for (const storage::JobRecord& j : page.items) JobToProto(j, nullptr, resp->add_jobs());
    resp->set_next_page_token(page.next_page_token);
    return absl::OkStatus();
  }());
}

grpc::Status CalibrationServiceImpl::CancelJob(grpc::ServerContext*,
                                               const calib::v1::CancelJobRequest* req,
                                               calib::v1::Job* resp) {
  return base::ToGrpcStatus([&]() -> absl::Status {
    RETURN_IF_ERROR(RequireNonEmpty(req->job_id(), "job_id"));
    ASSIGN_OR_RETURN(const storage::JobRecord job, ctx_->runner->Cancel(req->job_id()));
    return FillJob(*ctx_->store, job, resp);
  }());
}

grpc::Status CalibrationServiceImpl::WatchJob(
    grpc::ServerContext* context, const calib::v1::WatchJobRequest* req,
    grpc::ServerWriter<calib::v1::WatchJobResponse>* writer) {
  return base::ToGrpcStatus([&]() -> absl::Status {
    RETURN_IF_ERROR(RequireNonEmpty(req->job_id(), "job_id"));
    uint64_t version = ctx_->runner->version();
    std::string last_sent;
    while (true) {
      ASSIGN_OR_RETURN(const storage::JobRecord job, ctx_->store->GetJob(req->job_id()));
      calib::v1::WatchJobResponse msg;
      if (storage::IsTerminal(job.state)) {
        RETURN_IF_ERROR(FillJob(*ctx_->store, job, msg.mutable_job()));
        *msg.mutable_progress() = msg.job().progress();
        msg.set_done(true);
        writer->Write(msg);
        return absl::OkStatus();
      }
      JobToProto(job, nullptr, msg.mutable_job());
      *msg.mutable_progress() = msg.job().progress();
      msg.clear_job();
      std::string key;
      msg.progress().SerializeToString(&key);
      if (key != last_sent) {
        if (!writer->Write(msg)) return absl::CancelledError("the watcher went away");
        last_sent = key;
      }
      if (context->IsCancelled()) return absl::CancelledError("the watcher cancelled the call");
      if (ctx_->runner->shutting_down()) {
        return absl::UnavailableError(
            "the server is shutting down; the job continues after its restart: watch again then");
      }
      version = ctx_->runner->WaitForChange(version, absl::Milliseconds(250));
    }
  }());
}

grpc::Status CalibrationServiceImpl::GetJobResult(grpc::ServerContext*,
                                                  const calib::v1::GetJobResultRequest* req,
                                                  calib::v1::CalibrationResult* resp) {
  return base::ToGrpcStatus([&]() -> absl::Status {
    RETURN_IF_ERROR(RequireNonEmpty(req->job_id(), "job_id"));
    ASSIGN_OR_RETURN(const storage::JobRecord job, ctx_->store->GetJob(req->job_id()));
    if (job.state != storage::JobState::kSucceeded) {
      const std::string why = storage::IsTerminal(job.state)
                                  ? absl::StrCat(" (", job.error_message, ")")
                                  : std::string(": wait for it (WatchJob)");
      return absl::FailedPreconditionError(absl::StrCat("job '", job.job_id, "' is ",
                                                        storage::JobStateName(job.state),
                                                        ", it has no result", why));
    }
    ASSIGN_OR_RETURN(*resp, LoadResult(*ctx_->store, req->job_id()));
    return absl::OkStatus();
  }());
}

}  // namespace calib::server
