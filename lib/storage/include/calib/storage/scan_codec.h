// calib::storage scan codec: how raw scans are kept small. The packed float32 bytes are
// byte-shuffled (all first bytes of each float, then all second bytes, ...) and deflated
// with Huffman coding only; nearby coordinates share exponent and high mantissa bytes, so
// the shuffled planes compress well. Exposed for tests and tools.
#ifndef CALIB_STORAGE_SCAN_CODEC_H_
#define CALIB_STORAGE_SCAN_CODEC_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace calib::storage {

// The codec name stored beside each compressed scan.
inline constexpr char kScanCodecName[] = "shuffle4+zlib";

// Compresses `raw` (any length; a tail that is not a whole float is kept as is) at zlib
// `level` in [1, 9]. InvalidArgument for another level, Internal when zlib fails.
absl::StatusOr<std::string> CompressScan(absl::string_view raw, int level);

// The inverse of CompressScan. DataLoss when `compressed` is corrupt or does not expand to
// exactly `raw_size` bytes.
absl::StatusOr<std::string> DecompressScan(const std::string& compressed, int64_t raw_size);

}  // namespace calib::storage

#endif  // CALIB_STORAGE_SCAN_CODEC_H_
