// Units. Every interface of calib (proto, files, CLI, library headers) speaks millimetres
// and degrees, and the field or flag name says so (`position_mm`, `joints_deg`). Radians
// exist only inside the math; these are the one place the conversion factor lives.
#ifndef CALIB_BASE_UNITS_H_
#define CALIB_BASE_UNITS_H_

#include <numbers>

namespace calib {

inline constexpr double kDegToRad = std::numbers::pi / 180.0;
inline constexpr double kRadToDeg = 180.0 / std::numbers::pi;

constexpr double DegToRad(double deg) { return deg * kDegToRad; }
constexpr double RadToDeg(double rad) { return rad * kRadToDeg; }

}  // namespace calib

#endif  // CALIB_BASE_UNITS_H_
