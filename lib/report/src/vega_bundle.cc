#include "vega_bundle.h"

#include <string>

#include "absl/strings/str_cat.h"

namespace calib::report::internal {

std::string VegaBundleScript() {
  // Each UMD module sees `exports`, `module` and `require` and so takes its CommonJS
  // branch; `require` resolves the other modules by package name, lazily, once.
  std::string out =
      "(function(){var defs={},cache={};"
      "function req(n){if(cache[n])return cache[n].exports;var d=defs[n];"
      "if(!d)throw new Error('calib report: Vega module '+n+' is not embedded');"
      "var m={exports:{}};cache[n]=m;d.call(m.exports,m.exports,m,req);return m.exports;}\n";
  for (int i = 0; i < kNumVegaModules; ++i) {
    absl::StrAppend(&out, "defs['", kVegaModules[i].name, "']=function(exports,module,require){",
                    kVegaModules[i].source, "\n};\n");
  }
  absl::StrAppend(&out, "var vega={};");
  for (int i = 0; i < kNumVegaModules; ++i) {
    absl::StrAppend(&out, "Object.assign(vega,req('", kVegaModules[i].name, "'));");
  }
  // As packages/vega/index.js: the transforms are looked up by name in vega-dataflow.
  absl::StrAppend(&out,
                  "Object.assign(req('vega-dataflow').transforms,req('vega-transforms'),"
                  "req('vega-view-transforms'),req('vega-encode'));"
                  "window.vega=vega;})();\n");
  return out;
}

}  // namespace calib::report::internal
