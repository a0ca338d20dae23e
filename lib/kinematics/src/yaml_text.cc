#include "yaml_text.h"

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/text.h"

namespace calib::kinematics::internal {

absl::StatusOr<bool> IsYamlPath(const std::string& path, absl::string_view other_extension,
                                absl::string_view what) {
  const std::string lower = absl::AsciiStrToLower(path);
  if (absl::EndsWith(lower, ".yaml") || absl::EndsWith(lower, ".yml")) return true;
  if (absl::EndsWith(lower, other_extension)) return false;
  return absl::InvalidArgumentError(absl::StrCat(
      what, " '", path, "': unknown extension (use .yaml, .yml or ", other_extension, ")"));
}

std::string YamlQuoted(const std::string& text) {
  std::string out = "\"";
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (c < 0x20 || c == 0x7f) {
      out += absl::StrFormat("\\x%02x", c);
    } else {
      out += ch;
    }
  }
  out += '"';
  return out;
}

std::string YamlVector(const Eigen::Vector3d& v) {
  return absl::StrCat("[", base::RoundTripDecimal(v.x()), ", ", base::RoundTripDecimal(v.y()), ", ",
                      base::RoundTripDecimal(v.z()), "]");
}

}  // namespace calib::kinematics::internal
