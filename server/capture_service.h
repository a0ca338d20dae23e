// calib.v1.CaptureService: captures of a session. The logic lives in the gRPC-free ingest
// core (server/ingest/ingest.h); these methods move messages between gRPC and it.
#ifndef CALIB_SERVER_CAPTURE_SERVICE_H_
#define CALIB_SERVER_CAPTURE_SERVICE_H_

#include "calib/v1/capture.grpc.pb.h"
#include "server/ingest/ingest.h"
#include "server/service_context.h"

namespace calib::server {

class CaptureServiceImpl final : public calib::v1::CaptureService::Service {
 public:
  explicit CaptureServiceImpl(ServiceContext* ctx);
  // Header checks (BeginScanUpload) answer before any chunk is read; then the chunks
  // until the client half-closes; CANCELLED when the client went away.
  grpc::Status UploadCapture(grpc::ServerContext*,
                             grpc::ServerReader<calib::v1::UploadCaptureRequest>*,
                             calib::v1::UploadCaptureResponse*) override;
  grpc::Status AddMeasuredCapture(grpc::ServerContext*, const calib::v1::AddMeasuredCaptureRequest*,
                                  calib::v1::Capture*) override;
  grpc::Status GetCapture(grpc::ServerContext*, const calib::v1::GetCaptureRequest*,
                          calib::v1::Capture*) override;
  grpc::Status ListCaptures(grpc::ServerContext*, const calib::v1::ListCapturesRequest*,
                            calib::v1::ListCapturesResponse*) override;
  grpc::Status DeleteCapture(grpc::ServerContext*, const calib::v1::DeleteCaptureRequest*,
                             calib::v1::DeleteCaptureResponse*) override;
  grpc::Status ReprocessCapture(grpc::ServerContext*, const calib::v1::ReprocessCaptureRequest*,
                                calib::v1::Capture*) override;

 private:
  absl::StatusOr<storage::CaptureRecord> ReceiveUpload(
      grpc::ServerContext* context, grpc::ServerReader<calib::v1::UploadCaptureRequest>* reader);

  ServiceContext* ctx_;
  IngestContext ingest_;
};

}  // namespace calib::server

#endif  // CALIB_SERVER_CAPTURE_SERVICE_H_
