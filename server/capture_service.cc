// calib.v1.CaptureService: captures of a session. The logic lives in the gRPC-free ingest
// core (server/ingest/ingest.h); these methods move messages between gRPC and it.
#include <memory>
#include <utility>

#include "calib/base/grpc_status.h"
#include "calib/base/status_macros.h"
#include "calib/v1/capture.grpc.pb.h"
#include "server/access.h"
#include "server/convert.h"
#include "server/ingest/ingest.h"
#include "server/services.h"
#include "server/string_limits.h"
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
      : ctx_(ctx), ingest_{.store = ctx->store, .config = ctx->config, .estimate_apex = {}} {}

  // The header is checked (BeginScanUpload) before any chunk is read; then the chunks
  // until the client half-closes.
  grpc::Status UploadCapture(grpc::ServerContext* context,
                             grpc::ServerReader<v1::UploadCaptureRequest>* reader,
                             v1::UploadCaptureResponse* resp) override {
    const absl::StatusOr<storage::CaptureRecord> stored = ReceiveUpload(context, reader);
    if (ctx_->on_upload_finished) ctx_->on_upload_finished(stored.status());
    return AnswerCapture(stored, resp->mutable_capture());
  }

  grpc::Status AddMeasuredCapture(grpc::ServerContext* context,
                                  const v1::AddMeasuredCaptureRequest* req,
                                  v1::Capture* resp) override {
    CALIB_RETURN_IF_REFUSED(CheckRequestLimits(*req));
    CALIB_RETURN_IF_REFUSED(CallerForSession(*ctx_, context, req->session_id()).status());
    return AnswerCapture(IngestMeasured(ingest_, *req), resp);
  }

  grpc::Status GetCapture(grpc::ServerContext* context, const v1::GetCaptureRequest* req,
                          v1::Capture* resp) override {
    CALIB_RETURN_IF_REFUSED(CheckRequestLimits(*req));
    CALIB_RETURN_IF_REFUSED(CallerForSession(*ctx_, context, req->session_id()).status());
    if (absl::Status s = RequireNonEmpty(req->session_id(), "session_id"); !s.ok()) {
      return base::ToGrpcStatus(s);
    }
    return AnswerCapture(ctx_->store->GetCapture(req->session_id(), req->pose_id()), resp);
  }

  grpc::Status ListCaptures(grpc::ServerContext* context, const v1::ListCapturesRequest* req,
                            v1::ListCapturesResponse* resp) override {
    CALIB_RETURN_IF_REFUSED(CheckRequestLimits(*req));
    CALIB_RETURN_IF_REFUSED(CallerForSession(*ctx_, context, req->session_id()).status());
    absl::StatusOr<int> size = PageSize(req->page_size(), 100, kMaxCapturesPage);
    absl::Status s = RequireNonEmpty(req->session_id(), "session_id");
    if (s.ok()) s = size.status();
    if (!s.ok()) return base::ToGrpcStatus(s);
    return base::ToGrpcStatus(FillPage(
        ctx_->store->ListCaptures(req->session_id(), *size, req->page_token()), resp,
        [&](const storage::CaptureRecord& c) { CaptureToProto(c, resp->add_captures()); }));
  }

  grpc::Status DeleteCapture(grpc::ServerContext* context, const v1::DeleteCaptureRequest* req,
                             v1::DeleteCaptureResponse*) override {
    CALIB_RETURN_IF_REFUSED(CheckRequestLimits(*req));
    CALIB_RETURN_IF_REFUSED(CallerForSession(*ctx_, context, req->session_id()).status());
    absl::Status s = RequireNonEmpty(req->session_id(), "session_id");
    if (s.ok()) s = ctx_->store->DeleteCapture(req->session_id(), req->pose_id());
    return base::ToGrpcStatus(s);
  }

  grpc::Status ReprocessCapture(grpc::ServerContext* context,
                                const v1::ReprocessCaptureRequest* req,
                                v1::Capture* resp) override {
    CALIB_RETURN_IF_REFUSED(CheckRequestLimits(*req));
    CALIB_RETURN_IF_REFUSED(CallerForSession(*ctx_, context, req->session_id()).status());
    return AnswerCapture(server::ReprocessCapture(ingest_, req->session_id(), req->pose_id()),
                         resp);
  }

 private:
  absl::StatusOr<storage::CaptureRecord> ReceiveUpload(
      grpc::ServerContext* context, grpc::ServerReader<v1::UploadCaptureRequest>* reader) {
    // Refused before the first message is read; a cell token's upload is refused after
    // the header (whose session it names), before any chunk.
    ASSIGN_OR_RETURN(const auth::Caller caller, CallerOf(*ctx_, context));
    v1::UploadCaptureRequest msg;
    const bool got_first = reader->Read(&msg);
    if (got_first) RETURN_IF_ERROR(CheckRequestLimits(msg));
    ASSIGN_OR_RETURN(ScanUpload upload, BeginScanUpload(ingest_, got_first ? &msg : nullptr));
    RETURN_IF_ERROR(CheckSessionAccess(*ctx_, context, caller, upload.session));
    while (reader->Read(&msg)) {
      RETURN_IF_ERROR(CheckRequestLimits(msg));  // a second header, too
      RETURN_IF_ERROR(upload.assembler.Add(msg));
    }
    if (context->IsCancelled()) {
      return absl::CancelledError("the upload was cancelled by the client; nothing was stored");
    }
    return FinishScanUpload(ingest_, std::move(upload));
  }

  ServiceContext* ctx_;
  IngestContext ingest_;
};

}  // namespace

std::unique_ptr<grpc::Service> NewCaptureService(ServiceContext* ctx) {
  return std::make_unique<CaptureService>(ctx);
}

}  // namespace calib::server
