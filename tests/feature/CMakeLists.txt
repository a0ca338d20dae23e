calib_add_test(NAME feature_apex_test SOURCES apex_test.cc
               LIBS calib::feature calib::sim calib::base Threads::Threads)

# Boundaries of every quality gate and limit of ApexOptions (synthetic_corner.h builds
# clouds whose deciding figures are known by construction).
calib_add_test(NAME feature_quality_gates_test SOURCES quality_gates_test.cc
               LIBS calib::feature calib::sim calib::base absl::strings)
calib_add_test(NAME feature_apex_options_test SOURCES apex_options_test.cc
               LIBS calib::feature)

# The rigid-fit floor, computed independently with Ceres.
find_package(Ceres QUIET)
if(Ceres_FOUND)
  calib_add_test(NAME feature_rigid_floor_test SOURCES rigid_floor_test.cc
                 LIBS calib::feature calib::sim Ceres::ceres)
else()
  message(STATUS "Ceres not found: feature_rigid_floor_test is not built")
endif()
