calib_add_test(NAME sim_scanner_test SOURCES scanner_test.cc LIBS calib::sim calib::base Threads::Threads)
calib_add_test(NAME sim_cell_test SOURCES cell_test.cc dataset_test.cc
  LIBS calib::sim calib::dataset calib::kinematics)
target_include_directories(sim_cell_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
