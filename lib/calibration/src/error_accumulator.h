// Private: ErrorStats (count, max / mean |e|, RMS) of a stream of errors, for the held-out
// distance errors (problem.cc) and verification (verify.cc).
#ifndef CALIB_CALIBRATION_SRC_ERROR_ACCUMULATOR_H_
#define CALIB_CALIBRATION_SRC_ERROR_ACCUMULATOR_H_

#include <algorithm>
#include <cmath>

#include "calib/calibration/result.h"

namespace calib::calibration::internal {

class ErrorAccumulator {
 public:
  // Adds |e|.
  void Add(double e) {
    e = std::abs(e);
    max_ = std::max(max_, e);
    sum_ += e;
    sum_sq_ += e * e;
    ++count_;
  }
  // All zero when nothing was added.
  ErrorStats Stats() const {
    ErrorStats s;
    s.count = count_;
    if (count_ == 0) return s;
    s.max_abs_mm = max_;
    s.mean_abs_mm = sum_ / count_;
    s.rms_mm = std::sqrt(sum_sq_ / count_);
    return s;
  }

 private:
  double sum_ = 0, sum_sq_ = 0, max_ = 0;
  int count_ = 0;
};

}  // namespace calib::calibration::internal

#endif  // CALIB_CALIBRATION_SRC_ERROR_ACCUMULATOR_H_
