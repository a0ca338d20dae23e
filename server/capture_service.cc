// calib.v1.CaptureService: captures of a session. The logic lives in the gRPC-free ingest
// core (server/ingest/ingest.h); these methods move messages between gRPC and it.
#include <grpc/grpc.h>

#include <memory>
#include <utility>

#include "absl/strings/str_format.h"
#include "calib/base/grpc_status.h"
#include "calib/base/status_macros.h"
#include "calib/v1/capture.grpc.pb.h"
#include "server/convert.h"
#include "server/handler.h"
#include "server/ingest/ingest.h"
#include "server/services.h"
#include "server/validation.h"

namespace calib::server {
namespace {

namespace v1 = ::calib::v1;

grpc::Status AnswerCapture(const absl::StatusOr<storage::CaptureRecord>& capture,
                           v1::Capture* resp) {
  if (capture.ok()) CaptureToProto(*capture, resp);
  return base::ToGrpcStatus(capture.status());
}

class CaptureService final : public v1::CaptureService::Service {
 public:
  explicit CaptureService(ServiceContext* ctx)
      : ctx_(ctx),
        ingest_{.store = ctx->store,
                .config = ctx->config,
                .estimate_apex = ctx->estimate_apex,
                .upload_budget = ctx->upload_budget,
                .metrics = ctx->metrics} {}

  // The header is checked (BeginScanUpload) before any chunk is read; then the chunks
  // until the client half-closes. A cell token's upload is refused after the header (whose
  // session it names), before any chunk.
  grpc::Status UploadCapture(grpc::ServerContext* context,
                             grpc::ServerReader<v1::UploadCaptureRequest>* reader,
                             v1::UploadCaptureResponse* resp) override {
    return ServeStream(*ctx_, context, "UploadCapture", Access::Any(),
                       [&](const auth::Caller& caller) {
                         const absl::StatusOr<storage::CaptureRecord> stored =
                             ReceiveUpload(context, caller, *reader);
                         if (ctx_->on_upload_finished) ctx_->on_upload_finished(stored.status());
                         return AnswerCapture(stored, resp->mutable_capture());
                       });
  }

  grpc::Status AddMeasuredCapture(grpc::ServerContext* context,
                                  const v1::AddMeasuredCaptureRequest* req,
                                  v1::Capture* resp) override {
    return Serve(*ctx_, context, *req, Access::Session(req->session_id()),
                 [&] { return AnswerCapture(IngestMeasured(ingest_, *req), resp); });
  }

  grpc::Status GetCapture(grpc::ServerContext* context, const v1::GetCaptureRequest* req,
                          v1::Capture* resp) override {
    return Serve(*ctx_, context, *req, Access::Session(req->session_id()), [&] {
      if (absl::Status s = RequireNonEmpty(req->session_id(), "session_id"); !s.ok()) {
        return base::ToGrpcStatus(s);
      }
      return AnswerCapture(ctx_->store->GetCapture(req->session_id(), req->pose_id()), resp);
    });
  }

  grpc::Status ListCaptures(grpc::ServerContext* context, const v1::ListCapturesRequest* req,
                            v1::ListCapturesResponse* resp) override {
    return Serve(*ctx_, context, *req, Access::Session(req->session_id()), [&] {
      absl::StatusOr<int> size = PageSize(req->page_size(), 100, kMaxCapturesPage);
      absl::Status s = RequireNonEmpty(req->session_id(), "session_id");
      if (s.ok()) s = size.status();
      if (!s.ok()) return s;
      return FillPage(
          ctx_->store->ListCaptures(req->session_id(), *size, req->page_token()), resp,
          [&](const storage::CaptureRecord& c) { CaptureToProto(c, resp->add_captures()); });
    });
  }

  grpc::Status DeleteCapture(grpc::ServerContext* context, const v1::DeleteCaptureRequest* req,
                             v1::DeleteCaptureResponse*) override {
    return Serve(*ctx_, context, *req, Access::Session(req->session_id()), [&] {
      absl::Status s = RequireNonEmpty(req->session_id(), "session_id");
      if (s.ok()) s = ctx_->store->DeleteCapture(req->session_id(), req->pose_id());
      return s;
    });
  }

  grpc::Status ReprocessCapture(grpc::ServerContext* context,
                                const v1::ReprocessCaptureRequest* req,
                                v1::Capture* resp) override {
    return Serve(*ctx_, context, *req, Access::Session(req->session_id()), [&] {
      return AnswerCapture(server::ReprocessCapture(ingest_, req->session_id(), req->pose_id()),
                           resp);
    });
  }

 private:
  absl::StatusOr<storage::CaptureRecord> ReceiveUpload(
      grpc::ServerContext* context, const auth::Caller& caller,
      grpc::ServerReader<v1::UploadCaptureRequest>& reader) {
    // A stream silent for upload_idle_timeout_seconds is cancelled with DEADLINE_EXCEEDED
    // (the blocked Read returns false); the budget goes back when `upload` is dropped.
    std::unique_ptr<IdleWatchdog::Watch> idle;
    if (ctx_->upload_watchdog != nullptr) {
      idle = ctx_->upload_watchdog->Start([context, this] {
        grpc_call_cancel_with_status(context->c_call(), GRPC_STATUS_DEADLINE_EXCEEDED,
                                     IdleMessage().c_str(), nullptr);
      });
    }
    v1::UploadCaptureRequest msg;
    // The next message, its limits checked (a second header's too).
    auto read = [&] {
      absl::StatusOr<bool> got = ReadRequest(reader, msg);
      if (idle != nullptr) idle->Touch();
      return got;
    };
    const absl::StatusOr<bool> got_first = read();
    if (idle != nullptr && idle->fired()) return absl::DeadlineExceededError(IdleMessage());
    RETURN_IF_ERROR(got_first);
    ASSIGN_OR_RETURN(ScanUpload upload, BeginScanUpload(ingest_, *got_first ? &msg : nullptr));
    RETURN_IF_ERROR(CheckSessionAccess(*ctx_, context, caller, upload.session));
    if (ctx_->on_upload_begun) ctx_->on_upload_begun();
    while (true) {
      ASSIGN_OR_RETURN(const bool got, read());
      if (!got) break;
      if (ctx_->metrics != nullptr && msg.payload_case() == v1::UploadCaptureRequest::kChunk) {
        ctx_->metrics->AddUploadBytes(static_cast<int64_t>(msg.chunk().size()));
      }
      RETURN_IF_ERROR(upload.assembler.Add(msg));
    }
    if (idle != nullptr && idle->fired()) return absl::DeadlineExceededError(IdleMessage());
    idle.reset();  // the stream is over: the estimate and the store may take their time
    if (context->IsCancelled()) {
      return absl::CancelledError("the upload was cancelled by the client; nothing was stored");
    }
    return FinishScanUpload(ingest_, std::move(upload));
  }

  std::string IdleMessage() const {
    return absl::StrFormat(
        "the upload sent nothing for %g s (the server's upload_idle_timeout_seconds) and was "
        "ended; nothing was stored: send the chunks without pausing, then close the stream",
        ctx_->config.upload_idle_timeout_seconds);
  }

  ServiceContext* ctx_;
  IngestContext ingest_;
};

}  // namespace

std::unique_ptr<grpc::Service> NewCaptureService(ServiceContext* ctx) {
  return std::make_unique<CaptureService>(ctx);
}

}  // namespace calib::server
