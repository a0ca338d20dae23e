// Test helper: the simulator scan options shared by the feature tests.
#ifndef CALIB_TESTS_FEATURE_TEST_SCANS_H_
#define CALIB_TESTS_FEATURE_TEST_SCANS_H_

#include <cstddef>
#include <cstdint>

#include "calib/sim/scanner.h"

namespace calib::feature::test_util {

// `points` target points on the jig, 0.02 mm noise along the ray; `cluttered` adds 5 %
// outliers and the flange plate.
inline sim::ScanOptions BaseScan(std::uint64_t seed, std::size_t points, bool cluttered) {
  sim::ScanOptions so;
  so.target_points = points;
  so.noise_sigma_mm = 0.02;
  so.seed = seed;
  if (cluttered) {
    so.outlier_fraction = 0.05;
    so.flange_plate = true;
  }
  return so;
}

}  // namespace calib::feature::test_util

#endif  // CALIB_TESTS_FEATURE_TEST_SCANS_H_
