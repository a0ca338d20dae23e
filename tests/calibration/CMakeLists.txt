calib_add_test(NAME calibration_test
  SOURCES calibrate_test.cc identifiability_test.cc errors_test.cc end_to_end_test.cc
          solver_test.cc pose_model_test.cc verify_test.cc markers_test.cc
  LIBS calib::calibration calib::sim calib::feature calib::base absl::strings)
target_include_directories(calibration_test PRIVATE ${PROJECT_SOURCE_DIR}/lib/calibration/src)
