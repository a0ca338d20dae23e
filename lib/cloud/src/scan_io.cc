// Scan formats (names, extensions, sniffing) and the entry points that dispatch to the
// format readers and validate what they read. See scan_io.h; the readers are
// ply_reader.cc, pcd_reader.cc and xyz_reader.cc, validation is validation.cc, writing
// scan_writer.cc.
#include "calib/cloud/scan_io.h"

#include <filesystem>
#include <string_view>
#include <system_error>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "calib/base/status_macros.h"
#include "file_bytes.h"
#include "format_reader.h"
#include "text_tokenizer.h"

namespace calib::cloud {
namespace {

struct FormatName {
  ScanFormat format;
  const char* name;
};
// Names (ScanFormatName gives the first of a format) and file extensions.
constexpr FormatName kFormatNames[] = {{ScanFormat::kPly, "ply"},
                                       {ScanFormat::kPcd, "pcd"},
                                       {ScanFormat::kXyz, "xyz"},
                                       {ScanFormat::kXyz, "txt"}};
constexpr FormatName kFormatExtensions[] = {{ScanFormat::kPly, "ply"},
                                            {ScanFormat::kPcd, "pcd"},
                                            {ScanFormat::kXyz, "xyz"},
                                            {ScanFormat::kXyz, "txt"},
                                            {ScanFormat::kXyz, "asc"}};

// The format `lower_name` has in `table`, kUnknown when it is not there.
template <std::size_t N>
ScanFormat FormatIn(const FormatName (&table)[N], const std::string& lower_name) {
  for (const FormatName& n : table) {
    if (lower_name == n.name) return n.format;
  }
  return ScanFormat::kUnknown;
}

ScanFormat SniffFormat(std::string_view bytes) {
  if (bytes.starts_with("ply\n") || bytes.starts_with("ply\r\n")) return ScanFormat::kPly;
  // PCD files start with a '# .PCD' comment or the VERSION line.
  std::size_t p = 0;
  while (p < bytes.size() && internal::IsSpace(bytes[p])) ++p;
  const std::string_view rest = bytes.substr(p);
  if (rest.starts_with("# .PCD") || rest.starts_with("VERSION") || rest.starts_with("FIELDS")) {
    return ScanFormat::kPcd;
  }
  return ScanFormat::kXyz;
}

absl::Status ParseFormat(std::string_view bytes, ScanFormat format,
                         const ValidationOptions& options, std::vector<Eigen::Vector3f>* out) {
  switch (format) {
    case ScanFormat::kPly:
      return internal::ParsePly(bytes, options, out);
    case ScanFormat::kPcd:
      return internal::ParsePcd(bytes, options, out);
    case ScanFormat::kXyz:
      return internal::ParseXyz(bytes, options, out);
    case ScanFormat::kUnknown:
      break;
  }
  return absl::OkStatus();  // unreachable: the format was sniffed
}

}  // namespace

const char* ScanFormatName(ScanFormat format) {
  for (const FormatName& n : kFormatNames) {
    if (n.format == format) return n.name;
  }
  return "unknown";
}

ScanFormat ScanFormatFromName(const std::string& name) {
  return FormatIn(kFormatNames, absl::AsciiStrToLower(name));
}

ScanFormat ScanFormatFromPath(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext.empty()) return ScanFormat::kUnknown;
  return FormatIn(kFormatExtensions, absl::AsciiStrToLower(ext.substr(1)));  // without '.'
}

absl::StatusOr<PointCloud> ParseScanBytes(std::string_view bytes, ScanFormat format,
                                          const ValidationOptions& options, CloudReport* report) {
  RETURN_IF_ERROR(options.Validate());
  if (format == ScanFormat::kUnknown) format = SniffFormat(bytes);
  PointCloud cloud;
  RETURN_IF_ERROR(ParseFormat(bytes, format, options, &cloud.points));
  CloudReport r;
  r.format = format;
  const absl::Status valid = ValidateCloud(cloud, options, &r);
  if (report != nullptr) *report = r;
  RETURN_IF_ERROR(valid);
  return cloud;
}

absl::StatusOr<PointCloud> ParseScan(const std::string& bytes, ScanFormat format,
                                     const ValidationOptions& options, CloudReport* report) {
  return ParseScanBytes(bytes, format, options, report);
}

absl::StatusOr<PointCloud> ReadScan(const std::string& path, const ValidationOptions& options,
                                    CloudReport* report, ScanFormat format) {
  if (format == ScanFormat::kUnknown) format = ScanFormatFromPath(path);
  if (format == ScanFormat::kUnknown) {
    return absl::InvalidArgumentError(
        absl::StrCat(path,
                     ": unknown scan format; use a .ply, .pcd, .xyz, .txt or .asc file or name the "
                     "format"));
  }
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    return absl::NotFoundError(absl::StrCat(path, ": no such file"));
  }
  if (std::filesystem::is_directory(path, ec)) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": is a directory, not a scan file"));
  }
  internal::FileBytes file;
  RETURN_IF_ERROR(file.Open(path));
  absl::StatusOr<PointCloud> cloud = ParseScanBytes(file.view(), format, options, report);
  if (!cloud.ok()) {
    return absl::Status(cloud.status().code(), absl::StrCat(path, ": ", cloud.status().message()));
  }
  return cloud;
}

}  // namespace calib::cloud
