// calib::cloud scan I/O: read PLY (ascii and binary little/big endian), PCD (PCL's
// format: ascii, binary, binary_compressed) and plain XYZ text ("x y z" per line; extra
// columns ignored; '#' comments), and write PLY. Files are in millimetres.
//
// Every reader validates what it returns (see ValidateCloud): non-finite points are
// dropped and counted, an empty cloud or one with absurd coordinates is an error whose
// message says what was wrong with which file. No reader throws.
//
// Details of what is accepted:
//  - PLY: the element named "vertex" must have scalar properties x, y, z of any PLY
//    scalar type (float/double usually; integers are converted); other vertex properties
//    and other elements (before or after it, with list properties or not) are skipped.
//    Lines may end in CRLF. Points are converted to float.
//  - PCD: VERSION 0.7 style headers (FIELDS/SIZE/TYPE/COUNT/WIDTH/HEIGHT/VIEWPOINT/POINTS/
//    DATA); x, y, z must be single floats (TYPE F, SIZE 4 or 8); other fields of any size
//    and count are skipped; organized clouds' NaN points are dropped and counted. The
//    reader is our own (it parses from memory, for uploads); the tests check it against
//    files written by PCL in all three encodings.
//  - XYZ: the first three numbers of each line; columns separated by spaces, tabs, commas
//    or semicolons; '#' starts a comment; blank lines skipped. Any other text is an error
//    naming the line ("line 3: 'x' is not a number").
//  - A header's declared count is checked against the bytes present (binary) and against
//    ValidationOptions::max_points before anything is allocated; truncated or corrupt
//    files are InvalidArgument ("malformed PLY file: truncated: ..."), never a crash.
#ifndef CALIB_CLOUD_SCAN_IO_H_
#define CALIB_CLOUD_SCAN_IO_H_

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "calib/cloud/point_cloud.h"

namespace calib::cloud {

enum class ScanFormat { kUnknown, kPly, kPcd, kXyz };

// "ply", "pcd", "xyz"; and back (case-insensitive; "txt" is xyz).
const char* ScanFormatName(ScanFormat format);
ScanFormat ScanFormatFromName(const std::string& name);
// From the file extension (.ply, .pcd, .xyz, .txt, .asc).
ScanFormat ScanFormatFromPath(const std::string& path);

// Limits that a cloud must satisfy to be accepted.
struct ValidationOptions {
  std::size_t min_points = 100;            // fewer finite points than this: rejected
  std::size_t max_points = 50'000'000;     // more than this: rejected (memory guard)
  double max_abs_coordinate_mm = 100'000;  // |x|,|y|,|z| above this (100 m): rejected

  // InvalidArgument naming the offending field when the options are inconsistent.
  absl::Status Validate() const;
};

// What reading/validating a cloud found.
struct CloudReport {
  ScanFormat format = ScanFormat::kUnknown;
  std::size_t points_in = 0;           // points in the input, before validation
  std::size_t non_finite_dropped = 0;  // NaN/Inf points removed
  std::size_t points_kept = 0;
};

// Drops non-finite points (counted in `report`) and checks the limits. Errors:
// InvalidArgument ("scan is empty", "scan has 12 finite points, at least 100 needed",
// "point 17 has |coordinate| 3.2e+07 mm > 100000 mm"...).
absl::Status ValidateCloud(PointCloud& cloud, const ValidationOptions& options,
                           CloudReport* report = nullptr);

// Builds a cloud from a packed float32 xyz buffer (`count` points, 3*count floats,
// little-endian host order) and validates it.
absl::StatusOr<PointCloud> CloudFromPackedXyz(const float* xyz, std::size_t count,
                                              const ValidationOptions& options,
                                              CloudReport* report = nullptr);

// Reads a whole scan file into memory and parses it with ParseScanBytes; the format comes
// from the extension (ScanFormatFromPath) unless given. Errors: NotFound (no such file),
// InvalidArgument (unknown format, a directory, unreadable, malformed file, or validation
// failure), each message starting with the path.
absl::StatusOr<PointCloud> ReadScan(const std::string& path, const ValidationOptions& options = {},
                                    CloudReport* report = nullptr,
                                    ScanFormat format = ScanFormat::kUnknown);

// Parses a whole scan already in memory: the same formats, validation and errors as
// ReadScan, messages without the file name. With ScanFormat::kUnknown the format is
// sniffed from the bytes: a first line "ply" -> PLY; a first non-blank text "# .PCD",
// "VERSION" or "FIELDS" -> PCD; anything else -> XYZ. To take the format from a file name
// instead, pass ScanFormatFromPath(name). `bytes` is only read during the call and may
// hold any bytes at all (this is the entry point for fuzzing the readers): malformed input
// is an InvalidArgument error, never a crash, an out-of-bounds read, or an allocation
// beyond what the input and options.max_points allow. `report`, when given, is filled
// once the bytes have parsed (also when validation then fails) and left as it was on a
// parse error.
absl::StatusOr<PointCloud> ParseScanBytes(std::string_view bytes, ScanFormat format,
                                          const ValidationOptions& options = {},
                                          CloudReport* report = nullptr);

// ParseScanBytes for bytes held in a std::string.
absl::StatusOr<PointCloud> ParseScan(const std::string& bytes, ScanFormat format,
                                     const ValidationOptions& options = {},
                                     CloudReport* report = nullptr);

// Writes a PLY file (binary little-endian by default, float32 x y z; ascii writes the
// shortest decimal that reads back to the same float, so round trips are exact).
// InvalidArgument when the file cannot be created, Internal on a write error.
absl::Status WritePly(const std::string& path, const PointCloud& cloud, bool binary = true);
// Writes plain XYZ text, one point a line.
absl::Status WriteXyz(const std::string& path, const PointCloud& cloud);

}  // namespace calib::cloud

#endif  // CALIB_CLOUD_SCAN_IO_H_
