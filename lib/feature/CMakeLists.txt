add_library(calib_feature
  src/jig.cc
  src/apex.cc
)
add_library(calib::feature ALIAS calib_feature)
target_include_directories(calib_feature PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(calib_feature
  PUBLIC Eigen3::Eigen absl::status absl::statusor calib::cloud
  PRIVATE absl::strings absl::str_format absl::flat_hash_map)
calib_set_warnings(calib_feature)
