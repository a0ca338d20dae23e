# calib::kinematics: serial-arm model (Hayati D-H), FK, identification Jacobians, presets,
# model files (YAML / JSON).
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)

add_library(calib_kinematics
  src/robot_model.cc
  src/forward_kinematics.cc
  src/jacobian.cc
  src/presets.cc
  src/model_file.cc
)
add_library(calib::kinematics ALIAS calib_kinematics)
target_include_directories(calib_kinematics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(calib_kinematics
  PUBLIC Eigen3::Eigen absl::status absl::statusor absl::span
  PRIVATE absl::strings yaml-cpp nlohmann_json::nlohmann_json)
calib_set_warnings(calib_kinematics)
