// Raw scan compression: the packed float32 bytes are byte-shuffled (all first bytes, then
// all second bytes, ...: exponents and high mantissa bytes of nearby coordinates are
// similar, so their byte statistics are skewed) and then deflated (Huffman only).
#include "calib/storage/scan_codec.h"

#include <zlib.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_format.h"
#include "absl/strings/string_view.h"

namespace calib::storage {
namespace {

constexpr std::size_t kLanes = 4;  // bytes per float32

// The shuffle is not materialised: CompressScan feeds deflate one block of one plane at a
// time (kBlockFloats bytes), so compressing holds the input, the output and one block.
constexpr std::size_t kBlockFloats = 64 * 1024;

std::string Unshuffle(const std::string& shuffled) {
  const std::size_t n = shuffled.size() / kLanes;
  std::string out(shuffled.size(), '\0');
  const unsigned char* s = reinterpret_cast<const unsigned char*>(shuffled.data());
  char* dst = out.data();
  for (std::size_t i = 0; i < n; ++i) {
    const uint32_t v = static_cast<uint32_t>(s[i]) | (static_cast<uint32_t>(s[n + i]) << 8) |
                       (static_cast<uint32_t>(s[2 * n + i]) << 16) |
                       (static_cast<uint32_t>(s[3 * n + i]) << 24);
    std::memcpy(dst + i * kLanes, &v, kLanes);
  }
  for (std::size_t i = n * kLanes; i < shuffled.size(); ++i) out[i] = shuffled[i];
  return out;
}

}  // namespace

absl::StatusOr<std::string> CompressScan(absl::string_view raw, int level) {
  if (level < 1 || level > 9) {
    return absl::InvalidArgumentError(
        absl::StrFormat("scan compression level %d is not in [1, 9]", level));
  }
  // Huffman-only deflate: after the shuffle the redundancy is in the byte statistics of
  // each plane (exponents, high mantissa bytes), not in repeated strings, so LZ77 matching
  // costs ~3x the time for a slightly worse ratio (measured on 1M noisy points: 0.797 vs
  // 0.809 of the raw size). The stream is a standard zlib stream (uncompress reads it).
  z_stream z{};
  if (deflateInit2(&z, level, Z_DEFLATED, 15, 8, Z_HUFFMAN_ONLY) != Z_OK) {
    return absl::InternalError("zlib deflateInit2 failed");
  }
  uLong bound = deflateBound(&z, static_cast<uLong>(raw.size()));
  std::string out(bound, '\0');
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  const std::size_t n = raw.size() / kLanes;
  const auto* src = reinterpret_cast<const unsigned char*>(raw.data());
  std::string block(kBlockFloats, '\0');
  auto feed = [&](const unsigned char* data, std::size_t size, int flush) {
    z.next_in = const_cast<Bytef*>(data);
    z.avail_in = static_cast<uInt>(size);
    return deflate(&z, flush);
  };
  int rc = Z_OK;
  // Plane p holds byte p of every float (little-endian order of the packed input).
  for (std::size_t lane = 0; lane < kLanes && rc == Z_OK; ++lane) {
    for (std::size_t first = 0; first < n && rc == Z_OK; first += kBlockFloats) {
      const std::size_t count = std::min(kBlockFloats, n - first);
      auto* d = reinterpret_cast<unsigned char*>(block.data());
      for (std::size_t i = 0; i < count; ++i) d[i] = src[(first + i) * kLanes + lane];
      rc = feed(d, count, Z_NO_FLUSH);
    }
  }
  // A tail that is not a whole float is kept as is.
  if (rc == Z_OK) rc = feed(src + n * kLanes, raw.size() - n * kLanes, Z_FINISH);
  bound = z.total_out;
  deflateEnd(&z);
  if (rc != Z_STREAM_END) {
    return absl::InternalError(absl::StrFormat("zlib deflate failed (%d)", rc));
  }
  out.resize(bound);
  return out;
}

absl::StatusOr<std::string> DecompressScan(const std::string& compressed, int64_t raw_size) {
  if (raw_size < 0) return absl::DataLossError("stored scan has a negative size");
  std::string shuffled(static_cast<std::size_t>(raw_size), '\0');
  uLongf size = static_cast<uLongf>(raw_size);
  const int rc = uncompress(reinterpret_cast<Bytef*>(shuffled.data()), &size,
                            reinterpret_cast<const Bytef*>(compressed.data()),
                            static_cast<uLong>(compressed.size()));
  if (rc != Z_OK || static_cast<int64_t>(size) != raw_size) {
    return absl::DataLossError(absl::StrFormat(
        "stored scan is corrupt (zlib %d, %d of %d bytes); delete and re-upload the "
        "capture",
        rc, static_cast<int64_t>(size), raw_size));
  }
  return Unshuffle(shuffled);
}

}  // namespace calib::storage
