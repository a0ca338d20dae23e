calib_add_test(NAME base_test
  SOURCES status_macros_test.cc units_test.cc text_test.cc grpc_status_test.cc sync_test.cc
          file_test.cc rotation_test.cc
  LIBS calib::base calib::base_grpc calib_test_support)
