calib_add_test(NAME planning_test
  SOURCES observability_test.cc feasibility_test.cc plan_test.cc design_test.cc
  LIBS calib::planning calib::calibration calib::sim calib::kinematics calib::base)
target_include_directories(planning_test PRIVATE ${PROJECT_SOURCE_DIR}/lib/planning/src)
