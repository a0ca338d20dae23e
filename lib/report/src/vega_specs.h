// The report's charts as Vega 5 specs (JSON), rendered in the page with the SVG renderer.
// Each mark has a `name` ("<chart>_before", ...): Vega writes it as a CSS class of the
// mark's <g> element, which is how the browser test counts the marks.
#ifndef CALIB_REPORT_SRC_VEGA_SPECS_H_
#define CALIB_REPORT_SRC_VEGA_SPECS_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace calib::report::internal {

// Rows of the charts below.
struct BeforeAfter {  // a category (pose, fold) with a value before and after calibration
  std::string label;
  double before = 0.0;
  double after = 0.0;
};
struct LabeledValue {  // a category with one value
  std::string label;
  double value = 0.0;
};
struct ValueWithError {  // a value with its 2-sigma half-width
  std::string label;
  double value = 0.0;
  double two_sigma = 0.0;
};
struct PanelPoint {  // a point (x, y) of panel "q1", group "training" / "held-out"
  std::string panel;
  std::string group;
  double x = 0.0;
  double y = 0.0;
};
struct MatrixCell {  // cell (row, column) of a labelled square matrix
  std::string row;
  std::string column;
  double value = 0.0;
  bool flagged = false;
};
struct SeriesPoint {  // a point (x, y) of one line
  std::string series;
  double x = 0.0;
  double y = 0.0;
};

// Two bars per category, before (left) and after (right). Marks: <name>_before,
// <name>_after (one rect per category each).
nlohmann::json BeforeAfterBarsSpec(const std::string& name, const std::vector<BeforeAfter>& rows,
                                   const std::string& x_title, const std::string& y_title);

// One bar per category. Mark: <name>_bars.
nlohmann::json BarsSpec(const std::string& name, const std::vector<LabeledValue>& rows,
                        const std::string& x_title, const std::string& y_title);

// Histogram of `values` (Vega's bin transform, at most 20 bins). Mark: <name>_bins.
nlohmann::json HistogramSpec(const std::string& name, const std::vector<double>& values,
                             const std::string& x_title);

// Horizontal error bars: a point at `value` and a rule over [value - 2 sigma, value +
// 2 sigma] per row. Marks: <name>_rules, <name>_points.
nlohmann::json ErrorBarsSpec(const std::string& name, const std::vector<ValueWithError>& rows,
                             const std::string& x_title);

// Small multiples, one panel per `panel` (e.g. per joint), three a row: points coloured
// by group. Mark: <name>_points (all points of all panels).
nlohmann::json PanelScatterSpec(const std::string& name, const std::vector<PanelPoint>& points,
                                const std::string& x_title, const std::string& y_title);

// A heat map of a correlation matrix: one cell per entry coloured on [-1, 1] (diverging),
// rows and columns in the order of first appearance; flagged cells are outlined and carry
// their value. Marks: <name>_cells (every cell), <name>_flags (the flagged cells' labels).
nlohmann::json HeatmapSpec(const std::string& name, const std::vector<MatrixCell>& cells);

// Lines over x, one per series, with a point per value (log y axis: values must be > 0).
// Marks: <name>_lines, <name>_points.
nlohmann::json LinesSpec(const std::string& name, const std::vector<SeriesPoint>& points,
                         const std::string& x_title, const std::string& y_title);

}  // namespace calib::report::internal

#endif  // CALIB_REPORT_SRC_VEGA_SPECS_H_
