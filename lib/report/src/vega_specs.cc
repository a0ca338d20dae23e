#include "vega_specs.h"

#include <algorithm>
#include <string>
#include <vector>

namespace calib::report::internal {
namespace {

using nlohmann::json;

constexpr const char* kBlue = "#4c78a8";
constexpr const char* kOrange = "#f58518";

json Base(int width, int height) {
  return {{"$schema", "https://vega.github.io/schema/vega/v5.json"},
          {"width", width},
          {"height", height},
          {"padding", 5},
          {"autosize", {{"type", "fit-x"}, {"contains", "padding"}}}};
}

json Axis(const char* orient, const char* scale, const std::string& title) {
  json a = {{"orient", orient}, {"scale", scale}, {"title", title}};
  if (std::string(orient) == "bottom") a["labelOverlap"] = true;
  return a;
}

json Linear(const char* name, const char* data, json fields, const char* range, bool zero) {
  return {{"name", name},
          {"type", "linear"},
          {"domain", {{"data", data}, {"fields", std::move(fields)}}},
          {"range", range},
          {"nice", true},
          {"zero", zero}};
}

json Band(const char* name, const char* data, const char* range) {
  return {{"name", name},
          {"type", "band"},
          {"domain", {{"data", data}, {"field", "label"}}},
          {"range", range},
          {"padding", 0.2}};
}

json Color(std::vector<std::string> domain) {
  return {{"name", "color"}, {"type", "ordinal"}, {"domain", domain}, {"range", {kBlue, kOrange}}};
}

json Field(const char* scale, const char* field) { return {{"scale", scale}, {"field", field}}; }

json Tooltip(const std::string& expr) { return {{"signal", expr}}; }

// A mark drawn from `data`, with its "enter" encoding.
json Mark(const char* type, const std::string& name, const char* data, json enter) {
  return {{"type", type},
          {"name", name},
          {"from", {{"data", data}}},
          {"encode", {{"enter", std::move(enter)}}}};
}

// A rect mark over the band scale x, from `field` down to 0, `band_offset` / `band_width`
// of the band wide.
json BandBar(const std::string& name, const char* field, double band_offset, double band_width,
             const char* fill, const std::string& tooltip) {
  json x = Field("x", "label");
  x["band"] = band_offset;
  return Mark("rect", name, "table",
              {{"x", x},
               {"width", {{"scale", "x"}, {"band", band_width}}},
               {"y", Field("y", field)},
               {"y2", {{"scale", "y"}, {"value", 0}}},
               {"fill", {{"value", fill}}},
               {"tooltip", Tooltip(tooltip)}});
}

}  // namespace

json BeforeAfterBarsSpec(const std::string& name, const std::vector<BeforeAfter>& rows,
                         const std::string& x_title, const std::string& y_title) {
  json values = json::array();
  for (const BeforeAfter& r : rows) {
    values.push_back({{"label", r.label}, {"before", r.before}, {"after", r.after}});
  }
  json spec = Base(900, 220);
  spec["data"] = {{{"name", "table"}, {"values", values}}};
  spec["scales"] = {Band("x", "table", "width"),
                    Linear("y", "table", {"before", "after"}, "height", true),
                    Color({"before (nominal)", "after (calibrated)"})};
  spec["axes"] = {Axis("bottom", "x", x_title), Axis("left", "y", y_title)};
  spec["legends"] = {{{"fill", "color"}, {"orient", "top-right"}}};
  const std::string tip = "{'" + x_title +
                          "': datum.label, 'before (mm)': format(datum.before, '.4f'), "
                          "'after (mm)': format(datum.after, '.4f')}";
  spec["marks"] = {BandBar(name + "_before", "before", 0.0, 0.5, kBlue, tip),
                   BandBar(name + "_after", "after", 0.5, 0.5, kOrange, tip)};
  return spec;
}

json BarsSpec(const std::string& name, const std::vector<LabeledValue>& rows,
              const std::string& x_title, const std::string& y_title) {
  json values = json::array();
  for (const LabeledValue& r : rows) values.push_back({{"label", r.label}, {"value", r.value}});
  json spec = Base(900, 180);
  spec["data"] = {{{"name", "table"}, {"values", values}}};
  spec["scales"] = {Band("x", "table", "width"), Linear("y", "table", {"value"}, "height", true)};
  spec["axes"] = {Axis("bottom", "x", x_title), Axis("left", "y", y_title)};
  spec["marks"] = {
      BandBar(name + "_bars", "value", 0.0, 1.0, kBlue,
              "{'" + x_title + "': datum.label, 'value': format(datum.value, '.4g')}")};
  return spec;
}

json HistogramSpec(const std::string& name, const std::vector<double>& values,
                   const std::string& x_title) {
  json v = json::array();
  for (double x : values) v.push_back({{"v", x}});
  json spec = Base(420, 180);
  spec["autosize"] = "pad";
  spec["data"] = {
      {{"name", "raw"},
       {"values", v},
       {"transform", {{{"type", "extent"}, {"field", "v"}, {"signal", "ext"}}}}},
      {{"name", "table"},
       {"source", "raw"},
       {"transform",
        {{{"type", "bin"}, {"field", "v"}, {"extent", {{"signal", "ext"}}}, {"maxbins", 20}},
         {{"type", "aggregate"}, {"groupby", {"bin0", "bin1"}}}}}}};
  spec["scales"] = {Linear("x", "table", {"bin0", "bin1"}, "width", true),
                    Linear("y", "table", {"count"}, "height", true)};
  spec["axes"] = {Axis("bottom", "x", x_title), Axis("left", "y", "poses")};
  spec["marks"] = {
      Mark("rect", name + "_bins", "table",
           {{"x", Field("x", "bin0")},
            {"x2", {{"scale", "x"}, {"field", "bin1"}, {"offset", -1}}},
            {"y", Field("y", "count")},
            {"y2", {{"scale", "y"}, {"value", 0}}},
            {"fill", {{"value", kBlue}}},
            {"tooltip", Tooltip("{'from (mm)': format(datum.bin0, '.4f'), 'to (mm)': "
                                "format(datum.bin1, '.4f'), 'poses': datum.count}")}})};
  return spec;
}

json ErrorBarsSpec(const std::string& name, const std::vector<ValueWithError>& rows,
                   const std::string& x_title) {
  json values = json::array();
  for (const ValueWithError& r : rows) {
    values.push_back({{"label", r.label},
                      {"value", r.value},
                      {"lo", r.value - r.two_sigma},
                      {"hi", r.value + r.two_sigma}});
  }
  json spec = Base(700, 16 * static_cast<int>(rows.size()) + 20);
  spec["data"] = {{{"name", "table"}, {"values", values}}};
  spec["scales"] = {Linear("x", "table", {"lo", "hi", "value"}, "width", true),
                    Band("y", "table", "height")};
  spec["axes"] = {Axis("bottom", "x", x_title), Axis("left", "y", "")};
  const json tip = Tooltip(
      "{'parameter': datum.label, 'delta': format(datum.value, '.4g'), '-2 sigma': "
      "format(datum.lo, '.4g'), '+2 sigma': format(datum.hi, '.4g')}");
  json y_mid = Field("y", "label");
  y_mid["band"] = 0.5;
  spec["marks"] = {Mark("rule", name + "_rules", "table",
                        {{"x", Field("x", "lo")},
                         {"x2", Field("x", "hi")},
                         {"y", y_mid},
                         {"stroke", {{"value", kBlue}}},
                         {"strokeWidth", {{"value", 2}}}}),
                   Mark("symbol", name + "_points", "table",
                        {{"x", Field("x", "value")},
                         {"y", y_mid},
                         {"fill", {{"value", kOrange}}},
                         {"size", {{"value", 40}}},
                         {"tooltip", tip}})};
  return spec;
}

json PanelScatterSpec(const std::string& name, const std::vector<PanelPoint>& points,
                      const std::string& x_title, const std::string& y_title) {
  json values = json::array();
  for (const PanelPoint& p : points) {
    values.push_back({{"panel", p.panel}, {"group", p.group}, {"x", p.x}, {"y", p.y}});
  }
  constexpr int kW = 260, kH = 150;
  json spec = {{"$schema", "https://vega.github.io/schema/vega/v5.json"},
               {"padding", 5},
               {"autosize", "pad"},
               {"layout", {{"columns", 3}, {"padding", 24}}},
               {"data", {{{"name", "table"}, {"values", values}}}}};
  spec["scales"] = {{{"name", "y"},
                     {"type", "linear"},
                     {"domain", {{"data", "table"}, {"field", "y"}}},
                     {"range", {kH, 0}},
                     {"nice", true},
                     {"zero", true}},
                    Color({"training", "held-out"})};
  spec["legends"] = {{{"fill", "color"}, {"title", "poses"}}};
  json x_scale = {
      {"name", "x"},      {"type", "linear"}, {"domain", {{"data", "panel_data"}, {"field", "x"}}},
      {"range", {0, kW}}, {"nice", true},     {"zero", false}};
  json points_mark =
      Mark("symbol", name + "_points", "panel_data",
           {{"x", Field("x", "x")},
            {"y", Field("y", "y")},
            {"fill", Field("color", "group")},
            {"size", {{"value", 24}}},
            {"tooltip", Tooltip("{'angle (deg)': format(datum.x, '.2f'), 'error (mm)': "
                                "format(datum.y, '.4f'), 'poses': datum.group}")}});
  spec["marks"] = {
      {{"type", "group"},
       {"name", name + "_panels"},
       {"from", {{"facet", {{"data", "table"}, {"name", "panel_data"}, {"groupby", "panel"}}}}},
       {"sort", {{"field", "datum.panel"}}},
       {"title", {{"text", {{"signal", "parent.panel"}}}}},
       {"encode", {{"enter", {{"width", {{"value", kW}}}, {"height", {{"value", kH}}}}}}},
       {"scales", {x_scale}},
       {"axes", {Axis("bottom", "x", x_title), Axis("left", "y", y_title)}},
       {"marks", {points_mark}}}};
  return spec;
}

json HeatmapSpec(const std::string& name, const std::vector<MatrixCell>& cells) {
  json values = json::array();
  std::vector<std::string> labels;
  for (const MatrixCell& c : cells) {
    values.push_back(
        {{"row", c.row}, {"column", c.column}, {"value", c.value}, {"flagged", c.flagged}});
    if (std::find(labels.begin(), labels.end(), c.row) == labels.end()) labels.push_back(c.row);
  }
  const int side = std::max(120, 22 * static_cast<int>(labels.size()));
  json spec = Base(side, side);
  spec["autosize"] = "pad";
  spec["data"] = {{{"name", "table"}, {"values", values}},
                  {{"name", "flagged"},
                   {"source", "table"},
                   {"transform", {{{"type", "filter"}, {"expr", "datum.flagged"}}}}}};
  auto band = [&labels](const char* scale, const char* range) {
    return json{{"name", scale}, {"type", "band"}, {"domain", labels}, {"range", range}};
  };
  spec["scales"] = {band("x", "width"),
                    band("y", "height"),
                    {{"name", "color"},
                     {"type", "linear"},
                     {"domain", {-1, 1}},
                     {"range", {{"scheme", "blueorange"}}}}};
  json bottom = Axis("bottom", "x", "");
  bottom["labelAngle"] = -90;
  bottom["labelAlign"] = "right";
  bottom["labelBaseline"] = "middle";
  spec["axes"] = {bottom, Axis("left", "y", "")};
  spec["legends"] = {{{"fill", "color"}, {"title", "rho"}, {"orient", "right"}}};
  json center_x = Field("x", "column");
  center_x["band"] = 0.5;
  json center_y = Field("y", "row");
  center_y["band"] = 0.5;
  spec["marks"] = {Mark("rect", name + "_cells", "table",
                        {{"x", Field("x", "column")},
                         {"width", {{"scale", "x"}, {"band", 1}}},
                         {"y", Field("y", "row")},
                         {"height", {{"scale", "y"}, {"band", 1}}},
                         {"fill", Field("color", "value")},
                         {"stroke", {{"signal", "datum.flagged ? '#000' : null"}}},
                         {"strokeWidth", {{"value", 2}}},
                         {"tooltip", Tooltip("{'row': datum.row, 'column': datum.column, 'rho': "
                                             "format(datum.value, '.3f')}")}}),
                   Mark("text", name + "_flags", "flagged",
                        {{"x", center_x},
                         {"y", center_y},
                         {"align", {{"value", "center"}}},
                         {"baseline", {{"value", "middle"}}},
                         {"fontSize", {{"value", 8}}},
                         {"text", {{"signal", "format(datum.value, '.1f')"}}}})};
  return spec;
}

json LinesSpec(const std::string& name, const std::vector<SeriesPoint>& points,
               const std::string& x_title, const std::string& y_title) {
  json values = json::array();
  std::vector<std::string> series;
  for (const SeriesPoint& p : points) {
    values.push_back({{"series", p.series}, {"x", p.x}, {"y", p.y}});
    if (std::find(series.begin(), series.end(), p.series) == series.end())
      series.push_back(p.series);
  }
  json spec = Base(700, 220);
  spec["data"] = {{{"name", "table"}, {"values", values}}};
  json y = Linear("y", "table", {"y"}, "height", false);
  y["type"] = "log";
  spec["scales"] = {Linear("x", "table", {"x"}, "width", false), y, Color(series)};
  spec["axes"] = {Axis("bottom", "x", x_title), Axis("left", "y", y_title)};
  spec["legends"] = {{{"stroke", "color"}, {"orient", "top-right"}}};
  const json enter = {{"x", Field("x", "x")}, {"y", Field("y", "y")}};
  json line_enter = enter;
  line_enter["stroke"] = Field("color", "series");
  json point_enter = enter;
  point_enter["fill"] = Field("color", "series");
  point_enter["tooltip"] =
      Tooltip("{'series': datum.series, 'iteration': datum.x, 'RMS (mm)': format(datum.y, '.5f')}");
  spec["marks"] = {
      {{"type", "group"},
       {"from", {{"facet", {{"data", "table"}, {"name", "series_data"}, {"groupby", "series"}}}}},
       {"marks", {Mark("line", name + "_lines", "series_data", line_enter)}}},
      Mark("symbol", name + "_points", "table", point_enter)};
  return spec;
}

}  // namespace calib::report::internal
