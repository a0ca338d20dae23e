# calib::sim: the synthetic scanner (scanner.h) and the virtual cell (cell.h).
add_library(calib_sim
  src/scanner.cc src/occlusion.cc
  src/cell.cc src/dataset.cc
)
add_library(calib::sim ALIAS calib_sim)
target_include_directories(calib_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(calib_sim
  PUBLIC Eigen3::Eigen absl::status absl::statusor calib::feature calib::cloud calib::kinematics
  PRIVATE calib::base absl::strings absl::str_format)
calib_set_warnings(calib_sim)
