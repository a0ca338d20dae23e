# calib::cloud: the point-cloud type and scan file I/O.
add_library(calib_cloud INTERFACE)
add_library(calib::cloud ALIAS calib_cloud)
target_include_directories(calib_cloud INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(calib_cloud INTERFACE Eigen3::Eigen absl::status absl::statusor)
