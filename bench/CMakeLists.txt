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

# compensation_bench: true-arm position error at nominal vs compensated joints.
add_executable(compensation_bench compensation_bench.cc)
target_link_libraries(compensation_bench PRIVATE calib::compensation calib::calibration calib::sim)
calib_set_warnings(compensation_bench)

# Benches that start the built calibd as a separate process (tests/client/process.cc) and
# talk to it through calib::client.
function(calib_add_calibd_bench name)
  add_executable(${name} ${name}.cc ${PROJECT_SOURCE_DIR}/tests/client/process.cc)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/client
                             ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE calib::client calib::sim absl::strings)
  target_compile_definitions(${name} PRIVATE CALIBD_PATH="$<TARGET_FILE:calibd>")
  add_dependencies(${name} calibd)
  calib_set_warnings(${name})
endfunction()
if(TARGET calibd AND TARGET calib::client)
  # upload_bench: latency of a 1M-point upload + estimate, MB/s with 1 and 4 clients;
  # --concurrent N: calibd's peak RSS with N uploads at once.
  calib_add_calibd_bench(upload_bench)
  # load_bench: 16 cells x 64 scans at once, then 16 calibrations; errors, wall times,
  # calibd's peak RSS.
  calib_add_calibd_bench(load_bench)
endif()

# scan_bench: synthetic scanner render times, scan file read/write times and the stored-scan
# codec (ratio, encode and decode times).
add_executable(scan_bench scan_bench.cc)
target_link_libraries(scan_bench PRIVATE calib::sim calib::cloud calib::storage)
calib_set_warnings(scan_bench)

# planning_bench: planned vs random pose sets (indices, held-out error after calibrating).
add_executable(planning_bench planning_bench.cc)
target_link_libraries(planning_bench PRIVATE calib::planning calib::calibration calib::sim
                                             calib::kinematics calib::base)
calib_set_warnings(planning_bench)
