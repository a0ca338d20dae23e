// Quoting untrusted strings (ids, names, file contents) in error messages and logs.
#ifndef CALIB_BASE_TEXT_H_
#define CALIB_BASE_TEXT_H_

#include <cstddef>
#include <string>

#include "absl/strings/string_view.h"

namespace calib::base {

// `text` with control characters, quotes, backslashes and non-ASCII bytes escaped (C
// style: \n, \t, \x1b, ...) and cut to at most `max_bytes` input bytes, with "..." and the
// total length appended when cut. Safe to put into one log line or a gRPC status message.
std::string QuoteForMessage(absl::string_view text, std::size_t max_bytes = 64);

// `text` cut to at most `max_bytes` bytes at a UTF-8 character boundary (so that a proto
// string field or a gRPC status message stays valid UTF-8); unchanged when it fits.
std::string CutUtf8(absl::string_view text, std::size_t max_bytes);

// `v` as the shortest-safe decimal text that reads back to the same double ("%.17g"):
// the number format of every file calib writes (models, D-H tables, datasets, URDF).
std::string RoundTripDecimal(double v);

}  // namespace calib::base

#endif  // CALIB_BASE_TEXT_H_
