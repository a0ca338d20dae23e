# calib::calibration: distance-error identification (paper method and Levenberg-Marquardt),
# identifiability, standard errors, validation.
find_package(nlohmann_json REQUIRED)

add_library(calib_calibration
  src/options.cc
  src/problem.cc
  src/identifiability.cc
  src/calibrate.cc
  src/result_json.cc
)
add_library(calib::calibration ALIAS calib_calibration)
target_include_directories(calib_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(calib_calibration
  PUBLIC Eigen3::Eigen absl::status absl::statusor calib::kinematics
  PRIVATE absl::strings absl::str_format nlohmann_json::nlohmann_json)
calib_set_warnings(calib_calibration)
