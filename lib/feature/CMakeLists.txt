# calib::feature: the jig apex and orientation from a scan. Public headers: apex.h, jig.h;
# src/*.h are internal (namespace calib::feature::internal); the file map is in
# docs/feature.md.
add_library(calib_feature
  src/apex.cc
  src/apex_options.cc
  src/corner_search.cc
  src/face_inliers.cc
  src/jig.cc
  src/paper_strategy.cc
  src/plane_clustering.cc
  src/plane_fit.cc
  src/plane_sampling.cc
  src/quality_gates.cc
  src/refined_strategy.cc
  src/result_figures.cc
  src/rigid_fit.cc
  src/subsample.cc
  src/voxel_grid.cc
)
add_library(calib::feature ALIAS calib_feature)
target_include_directories(calib_feature PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(calib_feature
  PUBLIC Eigen3::Eigen absl::status absl::statusor calib::cloud
  PRIVATE calib::base absl::strings absl::str_format absl::flat_hash_map)
calib_set_warnings(calib_feature)
