// HTML building blocks of the report: escaping, numbers, tables, sections, embedded JSON.
// Everything that comes from the input (names, messages, reasons) goes through Escape()
// or JsonForScript(); nothing from the input reaches the page unescaped.
#ifndef CALIB_REPORT_SRC_HTML_H_
#define CALIB_REPORT_SRC_HTML_H_

#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "absl/strings/string_view.h"

namespace calib::report::internal {

// Text for an HTML text node or a quoted attribute value: & < > " ' escaped.
std::string Escape(absl::string_view text);

// `value` serialised as JSON that is safe inside <script type="application/json">: '<',
// '>' and '&' become \u003c, \u003e, \u0026 (so "</script>" or "<!--" in a string cannot
// end the element), invalid UTF-8 is replaced by U+FFFD (never throws), NaN/Inf = null.
std::string JsonForScript(const nlohmann::json& value);

// A number with `digits` significant digits ("0.0288", "1.2e-05"); "n/a" when not finite.
std::string Num(double value, int digits = 4);

// A table with a header row; cells are HTML (escape text with Escape()).
class Table {
 public:
  explicit Table(std::initializer_list<absl::string_view> headers, std::string css_class = "");
  // One row; `row_class` is added to the <tr> (e.g. "flag", "rejected").
  void AddRow(std::vector<std::string> cells_html, absl::string_view row_class = "");
  int rows() const { return rows_; }
  std::string Html() const;

 private:
  std::string head_;
  std::string body_;
  std::string css_class_;
  int rows_ = 0;
};

// <section id=...><h2>title</h2>body</section>.
std::string Section(absl::string_view id, absl::string_view title, absl::string_view body_html);

// A paragraph saying that the data for a part of the report is not in the input.
std::string NotInResult(absl::string_view what, absl::string_view why);

// A chart placeholder: a <div> the page script renders `spec` (a Vega spec) into, with
// the spec as JSON next to it. `name` becomes the element id ("chart-<name>").
std::string Chart(absl::string_view name, const nlohmann::json& spec, absl::string_view caption);

// A definition list of (term, HTML value) pairs.
std::string KeyValues(const std::vector<std::pair<std::string, std::string>>& items_html);

}  // namespace calib::report::internal

#endif  // CALIB_REPORT_SRC_HTML_H_
