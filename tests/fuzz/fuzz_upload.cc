// Fuzz target: the upload reassembler (server/ingest/upload_assembler.h), which takes
// calibd's UploadCapture stream apart from gRPC. The input is a whole stream:
//   u16 n (little-endian), n bytes: the UploadCaptureHeader message (protobuf wire bytes);
//   then records until the input ends: u8 kind, u16 n, n bytes, where an even kind is a
//   raw chunk (AddChunk) and an odd kind an UploadCaptureRequest message (Add).
// A record cut short by the end of the input carries the bytes that are left. Any status
// is fine (the first error ends the stream, as in the server); an upload that finishes
// must hold exactly the announced points, all finite, as the bytes sent.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include "absl/strings/string_view.h"
#include "calib/v1/capture.pb.h"
#include "server/ingest/upload_assembler.h"

namespace {

// Takes a u16 length and that many bytes (or what is left) from the front of `in`.
std::string_view TakeRecord(std::string_view& in) {
  std::size_t n = 0;
  for (int k = 0; k < 2 && !in.empty(); ++k) {
    n |= static_cast<std::size_t>(static_cast<unsigned char>(in.front())) << (8 * k);
    in.remove_prefix(1);
  }
  const std::string_view record = in.substr(0, n);
  in.remove_prefix(record.size());
  return record;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view in(reinterpret_cast<const char*>(data), size);
  calib::v1::UploadCaptureHeader header;
  const std::string_view header_bytes = TakeRecord(in);
  if (!header.ParseFromArray(header_bytes.data(), static_cast<int>(header_bytes.size()))) return 0;
  // Small limits, so that inputs of a few KiB reach them.
  calib::server::UploadLimits limits;
  limits.max_scan_points = 8192;
  limits.max_chunk_bytes = 4096;
  auto upload = calib::server::UploadAssembler::Create(header, limits);
  if (!upload.ok()) return 0;
  std::string sent;
  while (!in.empty()) {
    const bool message = (static_cast<unsigned char>(in.front()) & 1) != 0;
    in.remove_prefix(1);
    const std::string_view record = TakeRecord(in);
    absl::Status status;
    if (message) {
      calib::v1::UploadCaptureRequest request;
      if (!request.ParseFromArray(record.data(), static_cast<int>(record.size()))) return 0;
      status = upload->Add(request);
      if (status.ok()) sent += request.chunk();
    } else {
      status = upload->AddChunk(absl::string_view(record.data(), record.size()));
      if (status.ok()) sent += record;
    }
    if (!status.ok()) return 0;
  }
  auto points = std::move(*upload).Finish();
  if (!points.ok()) return 0;
  const auto count = static_cast<std::size_t>(header.point_count());
  if (points->point_count != header.point_count() || points->cloud.size() != count ||
      std::string(points->bytes()) != sent || sent.size() != 12 * count) {
    std::abort();
  }
  for (const Eigen::Vector3f& p : points->cloud.points) {
    if (!p.allFinite()) std::abort();
  }
  return 0;
}
