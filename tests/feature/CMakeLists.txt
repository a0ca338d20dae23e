calib_add_test(NAME feature_apex_test SOURCES apex_test.cc
               LIBS calib::feature calib::sim Threads::Threads)

# The rigid-fit floor, computed independently with Ceres.
find_package(Ceres QUIET)
if(Ceres_FOUND)
  calib_add_test(NAME feature_rigid_floor_test SOURCES rigid_floor_test.cc
                 LIBS calib::feature calib::sim Ceres::ceres)
else()
  message(STATUS "Ceres not found: feature_rigid_floor_test is not built")
endif()
