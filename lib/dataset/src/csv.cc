#include "csv.h"

#include <cmath>
#include <fstream>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "calib/base/file.h"
#include "calib/base/status_macros.h"

namespace calib::dataset::internal {

namespace fs = std::filesystem;

absl::StatusOr<Table> ReadCsv(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open ", path.string()));
  Table t;
  t.path = path;
  std::string line;
  int no = 0;
  while (std::getline(in, line)) {
    ++no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const absl::string_view s = absl::StripAsciiWhitespace(line);
    if (s.empty() || s[0] == '#') continue;
    std::vector<std::string> fields;
    for (absl::string_view f : absl::StrSplit(s, ',')) {
      fields.emplace_back(absl::StripAsciiWhitespace(f));
    }
    if (t.header.empty()) {
      t.header = std::move(fields);
      continue;
    }
    if (fields.size() != t.header.size()) {
      return absl::InvalidArgumentError(absl::StrFormat("%s line %d: %d fields, the header has %d",
                                                        path.string(), no, fields.size(),
                                                        t.header.size()));
    }
    t.rows.push_back(std::move(fields));
    t.lines.push_back(no);
  }
  if (t.header.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(path.string(), ": no header line"));
  }
  return t;
}

absl::StatusOr<int> JointColumns(const Table& t, std::size_t first) {
  int n = 0;
  for (std::size_t c = first; c < t.header.size(); ++c) {
    const std::string want = absl::StrCat("q", n + 1);
    if (t.header[c] != want && t.header[c] != want + "_deg") {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s: header column %d is '%s', expected '%s_deg' (joint columns q1_deg..qN_deg, "
          "in degrees)",
          t.path.string(), c + 1, t.header[c], want));
    }
    ++n;
  }
  return n;
}

absl::StatusOr<double> Number(const Table& t, std::size_t row, std::size_t column) {
  const std::string& s = t.rows[row][column];
  double v = 0;
  if (!absl::SimpleAtod(s, &v) || !std::isfinite(v)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s line %d, column %s: '%s' is not a finite number", t.path.string(),
                        t.lines[row], t.header[column], s));
  }
  return v;
}

absl::StatusOr<std::vector<double>> Numbers(const Table& t, std::size_t row, std::size_t first,
                                            int count) {
  std::vector<double> out;
  out.reserve(static_cast<std::size_t>(count));
  for (int k = 0; k < count; ++k) {
    ASSIGN_OR_RETURN(const double v, Number(t, row, first + static_cast<std::size_t>(k)));
    out.push_back(v);
  }
  return out;
}

std::string FormatNumber(double v) { return absl::StrFormat("%.17g", v); }

std::string JointHeader(int n) {
  std::string h;
  for (int k = 1; k <= n; ++k) absl::StrAppend(&h, ",q", k, "_deg");
  return h;
}

absl::Status WriteText(const fs::path& path, const std::string& text) {
  return base::WriteStringToFile(path.string(), text);
}

}  // namespace calib::dataset::internal
