#include "server/capture_service.h"

#include <utility>

#include "calib/base/grpc_status.h"
#include "calib/base/status_macros.h"
#include "server/convert.h"
#include "server/validation.h"

namespace calib::server {
namespace {

// The status of a call that answers one Capture.
grpc::Status AnswerCapture(const absl::StatusOr<storage::CaptureRecord>& capture,
                           calib::v1::Capture* resp) {
  if (capture.ok()) CaptureToProto(*capture, resp);
  return base::ToGrpcStatus(capture.status());
}

}  // namespace

CaptureServiceImpl::CaptureServiceImpl(ServiceContext* ctx)
    : ctx_(ctx), ingest_{.store = ctx->store, .config = ctx->config, .estimate_apex = {}} {}

absl::StatusOr<storage::CaptureRecord> CaptureServiceImpl::ReceiveUpload(
    grpc::ServerContext* context, grpc::ServerReader<calib::v1::UploadCaptureRequest>* reader) {
  calib::v1::UploadCaptureRequest msg;
  const bool got_first = reader->Read(&msg);
  ASSIGN_OR_RETURN(ScanUpload upload, BeginScanUpload(ingest_, got_first ? &msg : nullptr));
  while (reader->Read(&msg)) RETURN_IF_ERROR(upload.assembler.Add(msg));
  if (context->IsCancelled()) {
    return absl::CancelledError("the upload was cancelled by the client; nothing was stored");
  }
  return FinishScanUpload(ingest_, std::move(upload));
}

grpc::Status CaptureServiceImpl::UploadCapture(
    grpc::ServerContext* context, grpc::ServerReader<calib::v1::UploadCaptureRequest>* reader,
    calib::v1::UploadCaptureResponse* resp) {
  const absl::StatusOr<storage::CaptureRecord> stored = ReceiveUpload(context, reader);
  if (ctx_->on_upload_finished) ctx_->on_upload_finished(stored.status());
  return AnswerCapture(stored, resp->mutable_capture());
}

grpc::Status CaptureServiceImpl::AddMeasuredCapture(grpc::ServerContext*,
                                                    const calib::v1::AddMeasuredCaptureRequest* req,
                                                    calib::v1::Capture* resp) {
  return AnswerCapture(IngestMeasured(ingest_, *req), resp);
}

grpc::Status CaptureServiceImpl::GetCapture(grpc::ServerContext*,
                                            const calib::v1::GetCaptureRequest* req,
                                            calib::v1::Capture* resp) {
  if (absl::Status s = RequireNonEmpty(req->session_id(), "session_id"); !s.ok()) {
    return base::ToGrpcStatus(s);
  }
  return AnswerCapture(ctx_->store->GetCapture(req->session_id(), req->pose_id()), resp);
}

grpc::Status CaptureServiceImpl::ListCaptures(grpc::ServerContext*,
                                              const calib::v1::ListCapturesRequest* req,
                                              calib::v1::ListCapturesResponse* resp) {
  return base::ToGrpcStatus([&]() -> absl::Status {
    RETURN_IF_ERROR(RequireNonEmpty(req->session_id(), "session_id"));
    ASSIGN_OR_RETURN(const int size, PageSize(req->page_size(), 100));
    ASSIGN_OR_RETURN(const storage::Page<storage::CaptureRecord> page,
                     ctx_->store->ListCaptures(req->session_id(), size, req->page_token()));
    for (const storage::CaptureRecord& c : page.items) CaptureToProto(c, resp->add_captures());
    resp->set_next_page_token(page.next_page_token);
    return absl::OkStatus();
  }());
}

grpc::Status CaptureServiceImpl::ReprocessCapture(grpc::ServerContext*,
                                                  const calib::v1::ReprocessCaptureRequest* req,
                                                  calib::v1::Capture* resp) {
  return AnswerCapture(server::ReprocessCapture(ingest_, req->session_id(), req->pose_id()), resp);
}

grpc::Status CaptureServiceImpl::DeleteCapture(grpc::ServerContext*,
                                               const calib::v1::DeleteCaptureRequest* req,
                                               calib::v1::DeleteCaptureResponse*) {
  return base::ToGrpcStatus([&]() -> absl::Status {
    RETURN_IF_ERROR(RequireNonEmpty(req->session_id(), "session_id"));
    return ctx_->store->DeleteCapture(req->session_id(), req->pose_id());
  }());
}

}  // namespace calib::server
