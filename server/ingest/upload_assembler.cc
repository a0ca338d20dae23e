#include "server/ingest/upload_assembler.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <utility>

#include "absl/strings/str_format.h"

namespace calib::server {

static_assert(std::endian::native == std::endian::little,
              "POINT_FORMAT_XYZ_F32_LE is read in place: a little-endian host is required");

absl::string_view PackedPoints::bytes() const {
  return absl::string_view(reinterpret_cast<const char*>(cloud.points.data()),
                           static_cast<size_t>(point_count * kBytesPerPoint));
}

UploadAssembler::UploadAssembler(int64_t point_count, const UploadLimits& limits)
    : point_count_(point_count), expected_bytes_(point_count * kBytesPerPoint), limits_(limits) {
  // The whole scan at once: growing the buffer would copy it (and briefly hold two).
  // Untouched pages of the reservation cost no resident memory.
  cloud_.points.reserve(static_cast<size_t>(point_count));
}

absl::StatusOr<UploadAssembler> UploadAssembler::Create(
    const calib::v1::UploadCaptureHeader& header, const UploadLimits& limits) {
  if (header.point_format() != calib::v1::POINT_FORMAT_XYZ_F32_LE) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "point_format %d is not supported: use POINT_FORMAT_XYZ_F32_LE (packed little-endian "
        "float32 x, y, z in mm)",
        static_cast<int>(header.point_format())));
  }
  if (header.point_count() <= 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "point_count is %d: the scan is empty (a scan of the jig has thousands of points)",
        header.point_count()));
  }
  if (header.point_count() > limits.max_scan_points) {
    return absl::ResourceExhaustedError(
        absl::StrFormat("point_count %d exceeds the server's max_scan_points "
                        "%d: crop or subsample the scan around the jig",
                        header.point_count(), limits.max_scan_points));
  }
  return UploadAssembler(header.point_count(), limits);
}

absl::Status UploadAssembler::Add(const calib::v1::UploadCaptureRequest& message) {
  if (message.has_header()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "message %d is a second header: an upload carries one header, then chunks", chunks_ + 1));
  }
  return AddChunk(message.chunk());
}

absl::Status UploadAssembler::AddChunk(absl::string_view chunk) {
  ++chunks_;
  const auto size = static_cast<int64_t>(chunk.size());
  if (size > limits_.max_chunk_bytes) {
    return absl::ResourceExhaustedError(
        absl::StrFormat("chunk %d has %d bytes, above the server's limit of %d bytes: send "
                        "smaller chunks (nothing was stored)",
                        chunks_, size, limits_.max_chunk_bytes));
  }
  if (received_ + size > expected_bytes_) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "point count mismatch: the header announced %d points (%d bytes) but the stream "
        "carries more than that (at least %d bytes); nothing was stored",
        point_count_, expected_bytes_, received_ + size));
  }
  const auto need_points = static_cast<size_t>((received_ + size + kBytesPerPoint - 1) /
                                               kBytesPerPoint);
  if (need_points > cloud_.points.size()) cloud_.points.resize(need_points);  // within reserve
  std::memcpy(reinterpret_cast<char*>(cloud_.points.data()) + received_, chunk.data(),
              chunk.size());
  received_ += size;
  return absl::OkStatus();
}

absl::StatusOr<PackedPoints> UploadAssembler::Finish() && {
  if (received_ != expected_bytes_) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "point count mismatch: the header announced %d points (%d bytes) but the stream "
        "carried %d bytes (%.2f points); nothing was stored",
        point_count_, expected_bytes_, received_,
        static_cast<double>(received_) / static_cast<double>(kBytesPerPoint)));
  }
  int64_t non_finite = 0;
  int64_t first_bad = -1;
  for (int64_t i = 0; i < point_count_; ++i) {
    if (!cloud_.points[static_cast<size_t>(i)].allFinite()) {
      if (first_bad < 0) first_bad = i;
      ++non_finite;
    }
  }
  if (non_finite > 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "the scan has %d non-finite (NaN/Inf) points, the first is point %d: drop invalid "
        "points before uploading; nothing was stored",
        non_finite, first_bad));
  }
  PackedPoints out;
  out.cloud = std::move(cloud_);
  out.point_count = point_count_;
  return out;
}

}  // namespace calib::server
