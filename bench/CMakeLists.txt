# Benchmark programs: they print figures; they never pass or fail on time.

# feature_bench compares with PCL. PCL's CMake config drags in VTK (whose Debian config
# needs MPI), so the few PCL libraries used are located directly.
find_path(CALIB_PCL_INCLUDE_DIR pcl/segmentation/sac_segmentation.h PATH_SUFFIXES pcl-1.13)
find_library(CALIB_PCL_COMMON pcl_common)
find_library(CALIB_PCL_SAC pcl_sample_consensus)
find_library(CALIB_PCL_SEGMENTATION pcl_segmentation)
find_library(CALIB_PCL_FILTERS pcl_filters)
if(CALIB_PCL_INCLUDE_DIR AND CALIB_PCL_COMMON AND CALIB_PCL_SAC AND CALIB_PCL_SEGMENTATION
   AND CALIB_PCL_FILTERS)
  add_executable(feature_bench feature_bench.cc)
  target_include_directories(feature_bench SYSTEM PRIVATE ${CALIB_PCL_INCLUDE_DIR})
  target_link_libraries(feature_bench PRIVATE calib::feature calib::sim
    ${CALIB_PCL_SEGMENTATION} ${CALIB_PCL_SAC} ${CALIB_PCL_FILTERS} ${CALIB_PCL_COMMON})
  calib_set_warnings(feature_bench)
else()
  message(STATUS "PCL not found: feature_bench (PCL peer comparison) is not built")
endif()

# calibration_bench: time and accuracy of a 64-pose identification, per variant.
add_executable(calibration_bench calibration_bench.cc)
target_link_libraries(calibration_bench PRIVATE calib::calibration calib::sim)
calib_set_warnings(calibration_bench)

# upload_bench: calibd on loopback through calib::client (latency of a 1M-point upload +
# estimate, MB/s with 1 and 4 clients). Starts the built calibd as a separate process.
if(TARGET calibd AND TARGET calib::client)
  add_executable(upload_bench upload_bench.cc ${PROJECT_SOURCE_DIR}/tests/client/process.cc)
  target_include_directories(upload_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/client
                           ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(upload_bench PRIVATE calib::client calib::sim absl::strings)
  target_compile_definitions(upload_bench PRIVATE CALIBD_PATH="$<TARGET_FILE:calibd>")
  add_dependencies(upload_bench calibd)
  calib_set_warnings(upload_bench)

  # load_bench: 16 cells x 64 scans at once against one calibd, then 16 calibrations;
  # errors, wall times, calibd's peak RSS.
  add_executable(load_bench load_bench.cc ${PROJECT_SOURCE_DIR}/tests/client/process.cc)
  target_include_directories(load_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/client
                             ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(load_bench PRIVATE calib::client calib::sim absl::strings)
  target_compile_definitions(load_bench PRIVATE CALIBD_PATH="$<TARGET_FILE:calibd>")
  add_dependencies(load_bench calibd)
  calib_set_warnings(load_bench)
endif()

# scan_bench: synthetic scanner render times and scan file read/write times.
add_executable(scan_bench scan_bench.cc)
target_link_libraries(scan_bench PRIVATE calib::sim calib::cloud)
calib_set_warnings(scan_bench)
