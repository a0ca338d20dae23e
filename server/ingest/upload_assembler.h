// UploadAssembler: one UploadCapture stream put back together, as plain data (no gRPC):
// the header, then the chunks in order, then the packed points. It checks everything the
// bytes alone can tell (point format, point count against the server's limit, chunk size
// against the chunk limit, the total size against the header, finite coordinates); what
// needs the store (the session, its joints, a free pose) is the ingest core's part
// (server/ingest/ingest.h).
//
//   ASSIGN_OR_RETURN(UploadAssembler upload, UploadAssembler::Create(header, limits));
//   for (const std::string& chunk : chunks) RETURN_IF_ERROR(upload.AddChunk(chunk));
//   ASSIGN_OR_RETURN(PackedPoints points, std::move(upload).Finish());
//
// Chunks may split a point anywhere. The chunks are copied once, straight into the point
// cloud that the estimator and the store then use (no second copy of the scan). Its
// buffer is reserved for the header's point count at Create (the server's upload budget,
// upload_budget.h, has accounted for those bytes), but a reservation is address space
// only: resident memory grows with the bytes actually received. After an error the upload
// is over: the caller drops the assembler (nothing was stored).
#ifndef CALIB_SERVER_INGEST_UPLOAD_ASSEMBLER_H_
#define CALIB_SERVER_INGEST_UPLOAD_ASSEMBLER_H_

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "calib/cloud/point_cloud.h"
#include "calib/v1/capture.pb.h"

namespace calib::server {

// Bytes per point of POINT_FORMAT_XYZ_F32_LE: three little-endian float32 (x, y, z, mm).
inline constexpr int64_t kBytesPerPoint = 12;

// The server's upload limits (ServerConfig::max_scan_points, max_chunk_bytes).
struct UploadLimits {
  int64_t max_scan_points = 5'000'000;
  int64_t max_chunk_bytes = 1 << 20;
};

// The points of a complete upload (mm, scanner frame), in the order sent.
struct PackedPoints {
  cloud::PointCloud cloud;
  int64_t point_count = 0;
  // The same points as the raw little-endian bytes the client sent (what the store keeps).
  absl::string_view bytes() const;
};

class UploadAssembler {
 public:
  // Starts an upload announced by `header`. Errors: InvalidArgument when point_format is
  // not POINT_FORMAT_XYZ_F32_LE or point_count <= 0; ResourceExhausted when point_count is
  // above limits.max_scan_points. The header's session, pose and joints are not looked at.
  static absl::StatusOr<UploadAssembler> Create(const calib::v1::UploadCaptureHeader& header,
                                                const UploadLimits& limits);

  // One stream message after the header: its chunk (see AddChunk). InvalidArgument when
  // it is a second header.
  absl::Status Add(const calib::v1::UploadCaptureRequest& message);
  // The next chunk of packed bytes (any length, may cut a point). Errors:
  // ResourceExhausted when it is longer than limits.max_chunk_bytes; InvalidArgument
  // ("point count mismatch") when the bytes so far exceed 12 x point_count.
  absl::Status AddChunk(absl::string_view chunk);

  // After the last chunk. Errors, InvalidArgument: the bytes received are not exactly
  // 12 x point_count ("point count mismatch"), or a coordinate is NaN/Inf (the message
  // gives their number and the first point's index).
  absl::StatusOr<PackedPoints> Finish() &&;

  int64_t point_count() const { return point_count_; }
  int64_t chunks_received() const { return chunks_; }
  int64_t bytes_received() const { return received_; }

 private:
  UploadAssembler(int64_t point_count, const UploadLimits& limits);

  int64_t point_count_;
  int64_t expected_bytes_;
  UploadLimits limits_;
  cloud::PointCloud cloud_;  // ceil(received_ / 12) points; the last may be partial
  int64_t received_ = 0;
  int64_t chunks_ = 0;
};

}  // namespace calib::server

#endif  // CALIB_SERVER_INGEST_UPLOAD_ASSEMBLER_H_
