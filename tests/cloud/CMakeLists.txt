calib_add_test(NAME cloud_scan_io_test
               SOURCES scan_io_test.cc ply_reader_test.cc pcd_reader_test.cc xyz_reader_test.cc
                       scan_writer_test.cc validation_test.cc
               LIBS calib::cloud)

# PCD files written by PCL itself are the independent reference for our PCD reader. PCL's
# CMake package drags in VTK (whose config fails on Debian 12 without MPI), so the two
# libraries needed are found directly.
find_path(CALIB_PCL_IO_INCLUDE_DIR pcl/io/pcd_io.h PATH_SUFFIXES pcl-1.13)
find_library(CALIB_PCL_IO_LIB pcl_io)
find_library(CALIB_PCL_COMMON_LIB pcl_common)
find_package(Boost QUIET)
if(CALIB_PCL_IO_INCLUDE_DIR AND CALIB_PCL_IO_LIB AND CALIB_PCL_COMMON_LIB)
  calib_add_test(NAME cloud_pcd_pcl_test SOURCES pcd_pcl_test.cc
                 LIBS calib::cloud ${CALIB_PCL_IO_LIB} ${CALIB_PCL_COMMON_LIB})
  target_include_directories(cloud_pcd_pcl_test SYSTEM PRIVATE ${CALIB_PCL_IO_INCLUDE_DIR}
                             ${Boost_INCLUDE_DIRS})
else()
  message(WARNING "PCL (pcl_io, pcl_common) not found: the PCL cross-check of the PCD reader "
                  "is not built")
endif()
