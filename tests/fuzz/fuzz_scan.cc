// Fuzz target: calib::cloud::ParseScanBytes on untrusted bytes, one binary per format
// (CALIB_FUZZ_FORMAT). Any status is fine; a crash, hang, leak or sanitizer report is not.
// A cloud that parses must hold only finite points within the validation limits.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "calib/cloud/scan_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using calib::cloud::ScanFormat;
  // A view of the fuzzer's buffer itself (no copy), so a read past its end is reported.
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  calib::cloud::ValidationOptions options;
  options.min_points = 1;
  options.max_points = 1'000'000;  // bounded memory per input
  auto cloud = calib::cloud::ParseScanBytes(bytes, ScanFormat::CALIB_FUZZ_FORMAT, options);
  if (cloud.ok()) {
    if (cloud->size() < options.min_points || cloud->size() > options.max_points) std::abort();
    for (const auto& p : cloud->points) {
      for (int k = 0; k < 3; ++k) {
        if (!std::isfinite(p[k]) || std::abs(p[k]) > options.max_abs_coordinate_mm) std::abort();
      }
    }
  }
  return 0;
}
