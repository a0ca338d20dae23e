// The readers of the three scan formats (one .cc each), which ParseScanBytes (scan_io.cc)
// dispatches to, and the few helpers they share. Internal to calib::cloud.
//
// A reader parses the whole input from memory with explicit bounds checks: a count that a
// header declares is checked against options.max_points and against the bytes present
// before anything is allocated or read, so a truncated or lying file is an error, never
// an out-of-bounds read or a huge allocation.
#ifndef CALIB_CLOUD_SRC_FORMAT_READER_H_
#define CALIB_CLOUD_SRC_FORMAT_READER_H_

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "calib/cloud/scan_io.h"

namespace calib::cloud::internal {

// Each parses one file's bytes and appends its points to `*out` as they are (non-finite
// points included: validation is the caller's). Only options.max_points is used.
// Errors (InvalidArgument): "malformed PLY file: ..." (PCD, XYZ) for a malformed or
// truncated input, naming the header line or the row; "scan declares N points, more than
// max_points = M" (PLY, PCD: from the header) or "scan has more than max_points = M
// points" (XYZ: counted while reading).
absl::Status ParsePly(std::string_view bytes, const ValidationOptions& options,
                      std::vector<Eigen::Vector3f>* out);
absl::Status ParsePcd(std::string_view bytes, const ValidationOptions& options,
                      std::vector<Eigen::Vector3f>* out);
absl::Status ParseXyz(std::string_view bytes, const ValidationOptions& options,
                      std::vector<Eigen::Vector3f>* out);

// InvalidArgument "malformed <format> file: <detail>".
absl::Status Malformed(std::string_view format, std::string_view detail);

// `text` from an untrusted file for an error message: in single quotes, control and
// non-ASCII bytes escaped, cut after 40 bytes (base::QuoteForMessage).
std::string Quote(std::string_view text);

// "header line <index + 1> '<line>'": where a header error is.
std::string HeaderLine(std::size_t index, std::string_view line);

// OK when a header's declared point count is within options.max_points, else
// InvalidArgument "scan declares N points, more than max_points = M".
absl::Status CheckDeclaredPoints(std::uint64_t declared, const ValidationOptions& options);

// 0, 1, 2 for a field or property named "x", "y", "z"; -1 for any other name.
int AxisOfName(std::string_view name);
// The name of axis 0, 1, 2: "x", "y", "z".
std::string AxisName(int axis);

}  // namespace calib::cloud::internal

#endif  // CALIB_CLOUD_SRC_FORMAT_READER_H_
