// calib.v1.CalibrationService: calibration jobs with long-running-operation semantics
// (submit returns the QUEUED job at once; the JobRunner runs it; watch, cancel, result,
// report).
#include <cstdint>
#include <memory>
#include <string>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/time.h"
#include "calib/base/grpc_status.h"
#include "calib/base/status_macros.h"
#include "calib/base/text.h"
#include "calib/v1/job.grpc.pb.h"
#include "server/convert.h"
#include "server/handler.h"
#include "server/services.h"
#include "server/stored_job.h"
#include "server/string_limits.h"
#include "server/validation.h"
#include "server/verification.h"

namespace calib::server {
namespace {

namespace v1 = ::calib::v1;

class CalibrationService final : public v1::CalibrationService::Service {
 public:
  explicit CalibrationService(ServiceContext* ctx) : ctx_(ctx) {}

  grpc::Status SubmitCalibration(grpc::ServerContext* context,
                                 const v1::SubmitCalibrationRequest* req, v1::Job* resp) override {
    return Serve(*ctx_, context, *req, Access::Session(req->session_id()), [&]() -> absl::Status {
      ASSIGN_OR_RETURN(const storage::JobRecord job, Submit(*req));
      JobToProto(job, nullptr, resp);
      return absl::OkStatus();
    });
  }

  grpc::Status GetJob(grpc::ServerContext* context, const v1::GetJobRequest* req,
                      v1::Job* resp) override {
    return AnswerJob(context, *req, resp,
                     [&](const std::string& id) { return ctx_->store->GetJob(id); });
  }

  // A cell token's list holds only the jobs of its own sessions (a page may then be short).
  grpc::Status ListJobs(grpc::ServerContext* context, const v1::ListJobsRequest* req,
                        v1::ListJobsResponse* resp) override {
    return Serve(*ctx_, context, *req, Access::Session(req->session_id()),
                 [&](const auth::Caller& caller) -> absl::Status {
                   ASSIGN_OR_RETURN(const int size, PageSize(req->page_size(), 50, kMaxJobsPage));
                   absl::flat_hash_map<std::string, bool> visible;  // session id -> may see it
                   return FillPage(
                       ctx_->store->ListJobs(req->session_id(), size, req->page_token()), resp,
                       [&](const storage::JobRecord& j) {
                         if (SeesSession(caller, j.session_id, visible)) {
                           JobToProto(j, nullptr, resp->add_jobs());
                         }
                       });
                 });
  }

  grpc::Status CancelJob(grpc::ServerContext* context, const v1::CancelJobRequest* req,
                         v1::Job* resp) override {
    return AnswerJob(context, *req, resp,
                     [&](const std::string& id) { return ctx_->runner->Cancel(id); });
  }

  // Progress messages whenever the job's progress changes, then one with done = true and
  // the whole job. UNAVAILABLE when the server shuts down, CANCELLED when the watcher left.
  grpc::Status WatchJob(grpc::ServerContext* context, const v1::WatchJobRequest* req,
                        grpc::ServerWriter<v1::WatchJobResponse>* writer) override {
    return Serve(*ctx_, context, *req, Access::Job(req->job_id()),
                 [&] { return Watch(*context, req->job_id(), *writer); });
  }

  grpc::Status GetJobResult(grpc::ServerContext* context, const v1::GetJobResultRequest* req,
                            v1::CalibrationResult* resp) override {
    return Serve(*ctx_, context, *req, Access::Job(req->job_id()), [&]() -> absl::Status {
      ASSIGN_OR_RETURN(*resp, Result(req->job_id()));
      return absl::OkStatus();
    });
  }

  grpc::Status GetJobReport(grpc::ServerContext* context, const v1::GetJobReportRequest* req,
                            v1::JobReport* resp) override {
    return Serve(*ctx_, context, *req, Access::Job(req->job_id()), [&]() -> absl::Status {
      ASSIGN_OR_RETURN(*resp, RenderStoredJobReport(*ctx_->store, *ctx_->robots, req->job_id()));
      return absl::OkStatus();
    });
  }

  // Synchronous: the model against the session's accepted captures (server/verification.h).
  grpc::Status Verify(grpc::ServerContext* context, const v1::VerifyRequest* req,
                      v1::VerifyResponse* resp) override {
    // The session's caller check here; a job's, when the model is a job's, inside.
    return Serve(*ctx_, context, *req, Access::Session(req->session_id()), [&]() -> absl::Status {
      if (req->model_case() == v1::VerifyRequest::kJobId) {
        RETURN_IF_ERROR(CallerForJob(*ctx_, context, req->job_id()).status());
      }
      ASSIGN_OR_RETURN(*resp, RunVerification(*ctx_->store, *ctx_->robots, *req));
      return absl::OkStatus();
    });
  }

 private:
  // GetJob / CancelJob: the job as `act(req.job_id())` leaves it, for a caller that may
  // see it.
  template <typename Request, typename Act>
  grpc::Status AnswerJob(grpc::ServerContext* context, const Request& req, v1::Job* resp, Act act) {
    return Serve(*ctx_, context, req, Access::Job(req.job_id()), [&] {
      absl::Status s = RequireNonEmpty(req.job_id(), "job_id");
      if (s.ok()) s = FillJob(*ctx_->store, act(req.job_id()), resp);
      return s;
    });
  }

  // Whether `caller` may see session `session_id` (memoized in `visible`; a session that
  // cannot be read is not visible).
  bool SeesSession(const auth::Caller& caller, const std::string& session_id,
                   absl::flat_hash_map<std::string, bool>& visible) {
    if (auth::SeesAllSessions(caller.role)) return true;
    const auto [it, inserted] = visible.try_emplace(session_id, false);
    if (inserted) {
      absl::StatusOr<storage::SessionRecord> s = ctx_->store->GetSession(session_id);
      it->second = s.ok() && caller.MaySeeSession(s->owner);
    }
    return it->second;
  }

  absl::StatusOr<storage::JobRecord> Submit(const v1::SubmitCalibrationRequest& req) {
    ASSIGN_OR_RETURN(const storage::SessionRecord session,
                     LoadSession(*ctx_->store, req.session_id()));
    ASSIGN_OR_RETURN(const calibration::CalibrationOptions options, OptionsFromProto(req));
    RETURN_IF_ERROR(CheckJobDeadline(req.deadline_seconds(), ctx_->config.job_timeout_seconds,
                                     ctx_->config.max_job_deadline_seconds));
    if (ctx_->runner->shutting_down()) {
      return absl::UnavailableError("the server is shutting down: submit again after it restarts");
    }
    RETURN_IF_ERROR(RequireAcceptedCaptures(session, kMinCapturesForCalibration, "calibration",
                                            " (the paper uses 64)"));
    RETURN_IF_ERROR(CheckKFolds(options.k_folds, session));
    storage::JobRecord rec;
    rec.session_id = req.session_id();
    rec.display_name = req.display_name();
    rec.capture_count = session.accepted_capture_count;
    rec.max_iterations = options.max_iterations;
    rec.stage = "queued";
    // Stored and echoed in every Job (ListJobs too): only the known, limit-checked fields.
    v1::SubmitCalibrationRequest stored = req;
    stored.DiscardUnknownFields();
    stored.SerializeToString(&rec.request_data);
    ASSIGN_OR_RETURN(storage::JobRecord job, ctx_->store->CreateJob(rec));
    ctx_->runner->Enqueue(job.job_id);
    return job;
  }

  absl::Status Watch(grpc::ServerContext& context, const std::string& job_id,
                     grpc::ServerWriter<v1::WatchJobResponse>& writer) {
    RETURN_IF_ERROR(RequireNonEmpty(job_id, "job_id"));
    uint64_t version = ctx_->runner->version();
    std::string last_sent;
    while (true) {
      ASSIGN_OR_RETURN(const storage::JobRecord job, ctx_->store->GetJob(job_id));
      v1::WatchJobResponse msg;
      if (storage::IsTerminal(job.state)) {
        RETURN_IF_ERROR(FillJob(*ctx_->store, job, msg.mutable_job()));
        *msg.mutable_progress() = msg.job().progress();
        msg.set_done(true);
        writer.Write(msg);
        return absl::OkStatus();
      }
      JobToProto(job, nullptr, msg.mutable_job());
      *msg.mutable_progress() = msg.job().progress();
      msg.clear_job();
      std::string key;
      msg.progress().SerializeToString(&key);
      if (key != last_sent) {
        if (!writer.Write(msg)) return absl::CancelledError("the watcher went away");
        last_sent = key;
      }
      if (context.IsCancelled()) return absl::CancelledError("the watcher cancelled the call");
      if (ctx_->runner->shutting_down()) {
        return absl::UnavailableError(
            "the server is shutting down; the job continues after its restart: watch again then");
      }
      version = ctx_->runner->WaitForChange(version, absl::Milliseconds(250));
    }
  }

  absl::StatusOr<v1::CalibrationResult> Result(const std::string& job_id) {
    RETURN_IF_ERROR(RequireNonEmpty(job_id, "job_id"));
    ASSIGN_OR_RETURN(const storage::JobRecord job, ctx_->store->GetJob(job_id));
    if (job.state != storage::JobState::kSucceeded) {
      const std::string why = storage::IsTerminal(job.state)
                                  ? absl::StrCat(" (", job.error_message, ")")
                                  : std::string(": wait for it (WatchJob)");
      return absl::FailedPreconditionError(absl::StrCat("job '", job.job_id, "' is ",
                                                        storage::JobStateName(job.state),
                                                        ", it has no result", why));
    }
    return LoadResult(*ctx_->store, job_id);
  }

  ServiceContext* ctx_;
};

}  // namespace

std::unique_ptr<grpc::Service> NewCalibrationService(ServiceContext* ctx) {
  return std::make_unique<CalibrationService>(ctx);
}

}  // namespace calib::server
