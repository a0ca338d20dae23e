# calib::cloud: the point-cloud type and scan file I/O (PLY, PCD, XYZ).
# Public headers: include/calib/cloud/. Internal headers sit next to their sources in src/.
add_library(calib_cloud
  src/binary_scalar.cc
  src/file_bytes.cc
  src/format_reader.cc
  src/huge_pages.cc
  src/lzf.cc
  src/pcd_reader.cc
  src/ply_reader.cc
  src/scan_io.cc
  src/scan_writer.cc
  src/text_tokenizer.cc
  src/validation.cc
  src/xyz_reader.cc
)
add_library(calib::cloud ALIAS calib_cloud)
target_include_directories(calib_cloud PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(calib_cloud
  PUBLIC Eigen3::Eigen absl::status absl::statusor
  PRIVATE calib::base absl::strings absl::str_format)
calib_set_warnings(calib_cloud)
