// Raw scan compression: the packed float32 bytes are byte-shuffled (all first bytes, then
// all second bytes, ...: exponents and high mantissa bytes of nearby coordinates are
// similar, so their byte statistics are skewed) and then deflated (Huffman only).
#include "calib/storage/scan_codec.h"

#include <zlib.h>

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

// One pass over the input: each float's 4 bytes go to the 4 planes.
std::string Shuffle(absl::string_view raw) {
  const std::size_t n = raw.size() / kLanes;
  std::string out(raw.size(), '\0');
  unsigned char* d = reinterpret_cast<unsigned char*>(out.data());
  const char* src = raw.data();
  for (std::size_t i = 0; i < n; ++i) {
    uint32_t v;
    std::memcpy(&v, src + i * kLanes, kLanes);
    d[i] = static_cast<unsigned char>(v);
    d[n + i] = static_cast<unsigned char>(v >> 8);
    d[2 * n + i] = static_cast<unsigned char>(v >> 16);
    d[3 * n + i] = static_cast<unsigned char>(v >> 24);
  }
  // A tail that is not a whole float is copied as is.
  for (std::size_t i = n * kLanes; i < raw.size(); ++i) out[i] = raw[i];
  return out;
}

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
  const std::string shuffled = Shuffle(raw);
  // Huffman-only deflate: after the shuffle the redundancy is in the byte statistics of
  // each plane (exponents, high mantissa bytes), not in repeated strings, so LZ77 matching
  // costs ~3x the time for a slightly worse ratio (measured on 1M noisy points: 0.797 vs
  // 0.809 of the raw size). The stream is a standard zlib stream (uncompress reads it).
  z_stream z{};
  if (deflateInit2(&z, level, Z_DEFLATED, 15, 8, Z_HUFFMAN_ONLY) != Z_OK) {
    return absl::InternalError("zlib deflateInit2 failed");
  }
  uLong bound = deflateBound(&z, static_cast<uLong>(shuffled.size()));
  std::string out(bound, '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(shuffled.data()));
  z.avail_in = static_cast<uInt>(shuffled.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  const int rc = deflate(&z, Z_FINISH);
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
