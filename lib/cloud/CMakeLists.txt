# calib::cloud: the point-cloud type and scan file I/O (PLY, PCD, XYZ).
add_library(calib_cloud
  src/huge_pages.cc
  src/scan_io.cc
)
add_library(calib::cloud ALIAS calib_cloud)
target_include_directories(calib_cloud PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(calib_cloud
  PUBLIC Eigen3::Eigen absl::status absl::statusor
  PRIVATE absl::strings absl::str_format)
calib_set_warnings(calib_cloud)
