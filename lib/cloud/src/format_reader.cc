// The helpers shared by the format readers. See format_reader.h.
#include "format_reader.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "calib/base/text.h"

namespace calib::cloud::internal {

absl::Status Malformed(std::string_view format, std::string_view detail) {
  // (Debian's Abseil has its own string_view type: convert.)
  return absl::InvalidArgumentError(
      absl::StrCat("malformed ", std::string(format), " file: ", std::string(detail)));
}

std::string Quote(std::string_view text) {
  return absl::StrCat("'", base::QuoteForMessage(absl::string_view(text.data(), text.size()), 40),
                      "'");
}

std::string HeaderLine(std::size_t index, std::string_view line) {
  return absl::StrCat("header line ", index + 1, " ", Quote(line));
}

absl::Status CheckDeclaredPoints(std::uint64_t declared, const ValidationOptions& options) {
  if (declared <= options.max_points) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(
      "scan declares ", declared, " points, more than max_points = ", options.max_points));
}

int AxisOfName(std::string_view name) {
  if (name == "x") return 0;
  if (name == "y") return 1;
  if (name == "z") return 2;
  return -1;
}

std::string AxisName(int axis) { return std::string(1, "xyz"[axis]); }

}  // namespace calib::cloud::internal
