# calib::kinematics: serial-arm model (Hayati D-H), FK, identification Jacobians, presets,
# model files (YAML / JSON), tool-pose inverse kinematics (tool_pose_ik.h).
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)

calib_add_library(kinematics
  SOURCES src/robot_model.cc src/forward_kinematics.cc src/jacobian.cc src/presets.cc
          src/model_file.cc src/dh_table.cc src/tool_pose_ik.cc src/yaml_text.cc
  PUBLIC Eigen3::Eigen absl::status absl::statusor absl::span
  PRIVATE calib::base absl::strings yaml-cpp nlohmann_json::nlohmann_json)
