# calib::calibration: distance-error identification (paper method and Levenberg-Marquardt),
# identifiability, standard errors, validation.
calib_add_library(calibration
  SOURCES src/options.cc src/validate.cc src/split.cc src/problem.cc src/identifiability.cc
          src/fit.cc src/lm.cc src/paper.cc src/statistics.cc src/calibrate.cc src/verify.cc
  PUBLIC Eigen3::Eigen absl::status absl::statusor calib::kinematics
  PRIVATE calib::base absl::strings absl::str_format)
