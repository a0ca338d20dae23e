// LZF decompression, the compression of PCL's "DATA binary_compressed". Internal to
// calib::cloud.
#ifndef CALIB_CLOUD_SRC_LZF_H_
#define CALIB_CLOUD_SRC_LZF_H_

#include <cstddef>

namespace calib::cloud::internal {

// Decompresses the LZF stream `in[0, in_len)` into exactly `out_len` bytes at `out`.
// Every read and write is bounds-checked: false (with `out` partly written) when the
// stream is corrupt, i.e. a run or back reference would leave either buffer or reach
// before the start of the output, or when the stream does not fill `out` exactly.
//
// The stream is a sequence of items, each starting with a control byte c:
//  - c < 32: a literal run, the next c + 1 bytes copied as they are;
//  - c >= 32: a back reference of length (c >> 5) + 2 (when c >> 5 == 7, one more byte
//    is added to the length) at distance ((c & 31) << 8) + next byte + 1 behind the
//    output position; it may overlap what it produces.
bool LzfDecompress(const unsigned char* in, std::size_t in_len, unsigned char* out,
                   std::size_t out_len);

}  // namespace calib::cloud::internal

#endif  // CALIB_CLOUD_SRC_LZF_H_
