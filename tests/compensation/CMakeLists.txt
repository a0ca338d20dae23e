calib_add_test(NAME compensation_test
  SOURCES options_test.cc euler_angles_test.cc inverse_kinematics_test.cc compensate_test.cc
  LIBS calib::compensation calib::calibration calib::sim calib::kinematics calib::base
       calib_test_support)
