// calib::storage scan codec: how raw scans are kept small. The packed float32 bytes are
// byte-shuffled in blocks of 64 Ki floats (per block: all first bytes of each float, then
// all second bytes, ...; nearby coordinates share exponent and high mantissa bytes, so
// each plane has skewed byte statistics) and compressed with zstd. Scans stored by older
// calibd versions (whole-scan shuffle + zlib, codec "shuffle4+zlib") are still read.
//
// Encoding is separate from storing so that a caller can encode a scan on another thread
// while it does other work on the same bytes (calibd's ingest overlaps it with the apex
// estimate) and hand the store an EncodedScan.
#ifndef CALIB_STORAGE_SCAN_CODEC_H_
#define CALIB_STORAGE_SCAN_CODEC_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace calib::storage {

// The codec name written beside each new scan.
inline constexpr char kScanCodecName[] = "shuffle4x64k+zstd";
// The codec of scans written before zstd (read only).
inline constexpr char kZlibScanCodecName[] = "shuffle4+zlib";
// zstd levels of new scans: kMinScanCompressionLevel..9, negative levels are zstd's fast
// ones, 0 is zstd's default (3). The default, -1, encodes a 1M-point scan in less time than
// the apex estimate takes, at ~6 % more bytes than level 1 (docs/server.md, "Ingest").
inline constexpr int kMinScanCompressionLevel = -7;
inline constexpr int kDefaultScanCompressionLevel = -1;

// A raw scan as stored: `data` expands to `raw_size` bytes with the codec `codec`. An
// EncodedScan with an empty codec is "no scan" (a measured capture).
struct EncodedScan {
  std::string codec;
  int64_t raw_size = 0;
  std::string data;

  bool empty() const { return codec.empty(); }
};

// Encodes `raw` (any length; a tail that is not a whole float is kept as is) with
// kScanCodecName at zstd `level` in [kMinScanCompressionLevel, 9]. InvalidArgument for
// another level, Internal when zstd fails.
absl::StatusOr<EncodedScan> EncodeScan(absl::string_view raw, int level);

// The raw bytes of `scan`, for either codec. DataLoss when the data is corrupt or does not
// expand to exactly raw_size bytes, or the codec is unknown.
absl::StatusOr<std::string> DecodeScan(const EncodedScan& scan);

// The old codec (whole-scan byte shuffle, Huffman-only deflate at zlib `level` in
// [1, 9]), kept so that tests can write scans as older calibd versions did.
absl::StatusOr<EncodedScan> EncodeScanZlib(absl::string_view raw, int level);

}  // namespace calib::storage

#endif  // CALIB_STORAGE_SCAN_CODEC_H_
