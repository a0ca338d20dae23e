calib_add_test(NAME server_config_test SOURCES config_test.cc LIBS calib_server_lib)
calib_add_test(NAME server_test SOURCES server_test.cc
               LIBS calib_server_lib calib::sim calib::kinematics calib::calibration)
add_subdirectory(auth)
