calib_add_test(NAME kinematics_test
  SOURCES robot_model_test.cc jacobian_test.cc model_file_test.cc prismatic_test.cc
          dh_table_test.cc tool_pose_ik_test.cc
  LIBS calib::kinematics calib::base calib_test_support yaml-cpp absl::strings)
