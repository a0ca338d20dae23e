// Raw scan compression (see scan_codec.h). New scans: byte shuffle per block of 64 Ki
// floats, zstd with a content checksum. Old scans: whole-scan shuffle, Huffman-only zlib.
#include "calib/storage/scan_codec.h"

#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/string_view.h"

namespace calib::storage {
namespace {

constexpr std::size_t kLanes = 4;  // bytes per float32
// Floats per shuffle block: 256 KiB of input, small enough to stay in L2 while it is
// shuffled and fed to zstd, large enough that block boundaries cost no ratio.
constexpr std::size_t kBlockFloats = 64 * 1024;

absl::Status CheckLevel(int level, int min_level) {
  if (level < min_level || level > 9) {
    return absl::InvalidArgumentError(
        absl::StrFormat("scan compression level %d is not in [%d, 9]", level, min_level));
  }
  return absl::OkStatus();
}

// `count` floats at `src` -> their byte planes at `dst` (plane p = byte p of every float).
void ShuffleBlock(const unsigned char* src, std::size_t count, unsigned char* dst) {
  unsigned char* p0 = dst;
  unsigned char* p1 = dst + count;
  unsigned char* p2 = dst + 2 * count;
  unsigned char* p3 = dst + 3 * count;
  for (std::size_t i = 0; i < count; ++i) {
    p0[i] = src[kLanes * i];
    p1[i] = src[kLanes * i + 1];
    p2[i] = src[kLanes * i + 2];
    p3[i] = src[kLanes * i + 3];
  }
}

void UnshuffleBlock(const unsigned char* src, std::size_t count, unsigned char* dst) {
  const unsigned char* p0 = src;
  const unsigned char* p1 = src + count;
  const unsigned char* p2 = src + 2 * count;
  const unsigned char* p3 = src + 3 * count;
  for (std::size_t i = 0; i < count; ++i) {
    dst[kLanes * i] = p0[i];
    dst[kLanes * i + 1] = p1[i];
    dst[kLanes * i + 2] = p2[i];
    dst[kLanes * i + 3] = p3[i];
  }
}

absl::Status CorruptScan(absl::string_view why, int64_t raw_size) {
  return absl::DataLossError(absl::StrFormat(
      "stored scan is corrupt (%s; %d bytes expected); delete and re-upload the capture", why,
      raw_size));
}

absl::StatusOr<std::string> DecodeZstd(const EncodedScan& scan) {
  const unsigned long long content = ZSTD_getFrameContentSize(scan.data.data(), scan.data.size());
  if (content == ZSTD_CONTENTSIZE_ERROR || content == ZSTD_CONTENTSIZE_UNKNOWN ||
      content != static_cast<unsigned long long>(scan.raw_size)) {
    return CorruptScan("zstd frame header", scan.raw_size);
  }
  const auto raw_size = static_cast<std::size_t>(scan.raw_size);
  std::string shuffled(raw_size, '\0');
  const std::size_t got =
      ZSTD_decompress(shuffled.data(), shuffled.size(), scan.data.data(), scan.data.size());
  if (ZSTD_isError(got)) return CorruptScan(ZSTD_getErrorName(got), scan.raw_size);
  if (got != raw_size) return CorruptScan("short zstd frame", scan.raw_size);
  std::string out(raw_size, '\0');
  const auto* s = reinterpret_cast<const unsigned char*>(shuffled.data());
  auto* d = reinterpret_cast<unsigned char*>(out.data());
  const std::size_t n = raw_size / kLanes;
  for (std::size_t first = 0; first < n; first += kBlockFloats) {
    const std::size_t count = std::min(kBlockFloats, n - first);
    UnshuffleBlock(s + kLanes * first, count, d + kLanes * first);
  }
  std::memcpy(d + kLanes * n, s + kLanes * n, raw_size - kLanes * n);
  return out;
}

absl::StatusOr<std::string> DecodeZlib(const EncodedScan& scan) {
  std::string shuffled(static_cast<std::size_t>(scan.raw_size), '\0');
  uLongf size = static_cast<uLongf>(scan.raw_size);
  const int rc = uncompress(reinterpret_cast<Bytef*>(shuffled.data()), &size,
                            reinterpret_cast<const Bytef*>(scan.data.data()),
                            static_cast<uLong>(scan.data.size()));
  if (rc != Z_OK || static_cast<int64_t>(size) != scan.raw_size) {
    return CorruptScan(absl::StrFormat("zlib %d, %d bytes", rc, static_cast<int64_t>(size)),
                       scan.raw_size);
  }
  // The whole scan is one shuffle: plane p holds byte p of every float.
  const std::size_t n = shuffled.size() / kLanes;
  std::string out(shuffled.size(), '\0');
  const auto* s = reinterpret_cast<const unsigned char*>(shuffled.data());
  auto* d = reinterpret_cast<unsigned char*>(out.data());
  UnshuffleBlock(s, n, d);
  std::memcpy(d + kLanes * n, s + kLanes * n, shuffled.size() - kLanes * n);
  return out;
}

}  // namespace

absl::StatusOr<EncodedScan> EncodeScan(absl::string_view raw, int level) {
  if (absl::Status s = CheckLevel(level, kMinScanCompressionLevel); !s.ok()) return s;
  std::unique_ptr<ZSTD_CCtx, decltype(&ZSTD_freeCCtx)> cctx(ZSTD_createCCtx(), ZSTD_freeCCtx);
  if (cctx == nullptr) return absl::ResourceExhaustedError("zstd could not allocate a context");
  auto check = [](std::size_t rc) -> absl::Status {
    if (!ZSTD_isError(rc)) return absl::OkStatus();
    return absl::InternalError(absl::StrCat("zstd failed: ", ZSTD_getErrorName(rc)));
  };
  // The frame records the raw size and a checksum of the content, so DecodeScan detects a
  // truncated or altered scan.
  if (absl::Status s = check(ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_compressionLevel, level));
      !s.ok()) {
    return s;
  }
  if (absl::Status s = check(ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_checksumFlag, 1)); !s.ok()) {
    return s;
  }
  if (absl::Status s = check(ZSTD_CCtx_setPledgedSrcSize(cctx.get(), raw.size())); !s.ok()) {
    return s;
  }
  EncodedScan out;
  out.codec = kScanCodecName;
  out.raw_size = static_cast<int64_t>(raw.size());
  out.data.resize(ZSTD_compressBound(raw.size()));
  ZSTD_outBuffer sink{out.data.data(), out.data.size(), 0};
  const auto* src = reinterpret_cast<const unsigned char*>(raw.data());
  const std::size_t n = raw.size() / kLanes;
  // One block is shuffled at a time and streamed: encoding holds the input, the output and
  // 256 KiB, never a shuffled copy of the whole scan.
  std::string block(kLanes * kBlockFloats, '\0');
  auto* shuffled = reinterpret_cast<unsigned char*>(block.data());
  for (std::size_t first = 0; first < n; first += kBlockFloats) {
    const std::size_t count = std::min(kBlockFloats, n - first);
    ShuffleBlock(src + kLanes * first, count, shuffled);
    ZSTD_inBuffer in{shuffled, kLanes * count, 0};
    while (in.pos < in.size) {
      if (absl::Status s = check(ZSTD_compressStream2(cctx.get(), &sink, &in, ZSTD_e_continue));
          !s.ok()) {
        return s;
      }
    }
  }
  // A tail that is not a whole float is kept as is.
  ZSTD_inBuffer tail{src + kLanes * n, raw.size() - kLanes * n, 0};
  for (;;) {
    const std::size_t left = ZSTD_compressStream2(cctx.get(), &sink, &tail, ZSTD_e_end);
    if (absl::Status s = check(left); !s.ok()) return s;
    if (left == 0) break;
  }
  out.data.resize(sink.pos);  // no shrink_to_fit: that would copy the blob once more
  return out;
}

absl::StatusOr<std::string> DecodeScan(const EncodedScan& scan) {
  if (scan.raw_size < 0) return absl::DataLossError("stored scan has a negative size");
  if (scan.codec == kScanCodecName) return DecodeZstd(scan);
  if (scan.codec == kZlibScanCodecName) return DecodeZlib(scan);
  return absl::DataLossError(
      absl::StrFormat("stored scan has unknown codec '%s'", absl::CEscape(scan.codec)));
}

absl::StatusOr<EncodedScan> EncodeScanZlib(absl::string_view raw, int level) {
  if (absl::Status s = CheckLevel(level, 1); !s.ok()) return s;
  std::string shuffled(raw.size(), '\0');
  const std::size_t n = raw.size() / kLanes;
  ShuffleBlock(reinterpret_cast<const unsigned char*>(raw.data()), n,
               reinterpret_cast<unsigned char*>(shuffled.data()));
  std::memcpy(shuffled.data() + kLanes * n, raw.data() + kLanes * n, raw.size() - kLanes * n);
  z_stream z{};
  if (deflateInit2(&z, level, Z_DEFLATED, 15, 8, Z_HUFFMAN_ONLY) != Z_OK) {
    return absl::InternalError("zlib deflateInit2 failed");
  }
  EncodedScan out;
  out.codec = kZlibScanCodecName;
  out.raw_size = static_cast<int64_t>(raw.size());
  out.data.resize(deflateBound(&z, static_cast<uLong>(raw.size())));
  z.next_in = reinterpret_cast<Bytef*>(shuffled.data());
  z.avail_in = static_cast<uInt>(shuffled.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data.data());
  z.avail_out = static_cast<uInt>(out.data.size());
  const int rc = deflate(&z, Z_FINISH);
  out.data.resize(z.total_out);
  deflateEnd(&z);
  if (rc != Z_STREAM_END) {
    return absl::InternalError(absl::StrFormat("zlib deflate failed (%d)", rc));
  }
  return out;
}

}  // namespace calib::storage
