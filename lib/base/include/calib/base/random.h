#ifndef CALIB_BASE_RANDOM_H_
#define CALIB_BASE_RANDOM_H_

// Draws whose order does not depend on the compiler.
//
// C++ leaves the evaluation order of function arguments unspecified: gcc evaluates
// `Eigen::Vector3d(d(rng), d(rng), d(rng))` right to left, clang left to right, so one seed
// gave two different simulated cells (found when the clang ASan build disagreed with the
// gcc build on a simulated calibration). Every vector of random components goes through
// DrawVector3, which draws z, then y, then x: the order gcc used, so the datasets and
// figures made before this helper existed are unchanged.

#include <Eigen/Core>

namespace calib::base {

template <class Distribution, class Engine>
Eigen::Vector3d DrawVector3(Distribution& distribution, Engine& engine) {
  const double z = distribution(engine);
  const double y = distribution(engine);
  const double x = distribution(engine);
  return Eigen::Vector3d(x, y, z);
}

}  // namespace calib::base

#endif  // CALIB_BASE_RANDOM_H_
