// The XYZ text reader: the first three numbers of each line. See format_reader.h.
#include <algorithm>
#include <cstddef>
#include <string_view>
#include <vector>

#include "absl/strings/str_cat.h"
#include "calib/base/status_macros.h"
#include "format_reader.h"
#include "point_buffer.h"
#include "text_tokenizer.h"

namespace calib::cloud::internal {
namespace {

// Columns are separated by spaces, tabs, commas or semicolons.
bool IsSeparator(char c) { return IsSpace(c) || c == ',' || c == ';'; }

// Up to three numbers from the start of `line` (comment already removed) into `v`;
// returns how many, or an error naming line `line_no` when a column is not a number.
absl::Status LeadingNumbers(std::string_view line, std::size_t line_no, double v[3], int* n) {
  const char* p = line.data();
  const char* const end = line.data() + line.size();
  *n = 0;
  while (*n < 3) {
    while (p < end && IsSeparator(*p)) ++p;
    if (p >= end) break;
    const char* b = p;
    while (p < end && !IsSeparator(*p)) ++p;
    const std::string_view token(b, static_cast<std::size_t>(p - b));
    if (!ParseDouble(token, &v[*n])) {
      return Malformed("XYZ", absl::StrCat("line ", line_no, ": ", Quote(token),
                                           " is not a number (comment header lines out with '#')"));
    }
    ++*n;
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ParseXyz(std::string_view bytes, const ValidationOptions& options,
                      std::vector<Eigen::Vector3f>* out) {
  // About one point per 12 bytes (a short line), never more than max_points.
  ReservePoints(out, std::min<std::size_t>(bytes.size() / 12 + 1, options.max_points));
  std::size_t pos = 0;
  std::size_t line_no = 0;
  while (pos < bytes.size()) {
    std::size_t nl = bytes.find('\n', pos);
    if (nl == std::string_view::npos) nl = bytes.size();
    std::string_view line = bytes.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    line = line.substr(0, line.find('#'));
    double v[3];
    int n = 0;
    RETURN_IF_ERROR(LeadingNumbers(line, line_no, v, &n));
    if (n == 0) continue;  // blank or comment
    if (n < 3) {
      return Malformed("XYZ", absl::StrCat("line ", line_no, " has ", n,
                                           " number(s), expected at least 3 (x y z)"));
    }
    if (out->size() >= options.max_points) {
      return absl::InvalidArgumentError(
          absl::StrCat("scan has more than max_points = ", options.max_points, " points"));
    }
    out->emplace_back(static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]));
  }
  return absl::OkStatus();
}

}  // namespace calib::cloud::internal
