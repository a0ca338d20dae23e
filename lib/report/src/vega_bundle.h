// The Vega 5 charting library (Debian's libjs-vega), embedded at build time.
#ifndef CALIB_REPORT_SRC_VEGA_BUNDLE_H_
#define CALIB_REPORT_SRC_VEGA_BUNDLE_H_

#include <string>

namespace calib::report::internal {

// One UMD module of Vega: its package name ("vega-scale") and minified source.
struct VegaModule {
  const char* name;
  const char* source;
};

// Defined in the generated vega_modules.cc (lib/report/embed_vega.cmake), in dependency
// order.
extern const VegaModule kVegaModules[];
extern const int kNumVegaModules;

// A classic script (no modules, no network) that defines `window.vega` with everything
// the modules export, and the data transforms registered as the full Vega bundle does.
// The sources contain neither "</script" nor "<!--", so it can be inlined in <script>.
std::string VegaBundleScript();

}  // namespace calib::report::internal

#endif  // CALIB_REPORT_SRC_VEGA_BUNDLE_H_
