find_package(nlohmann_json REQUIRED)
calib_add_test(NAME calibration_test
  SOURCES calibrate_test.cc identifiability_test.cc errors_test.cc end_to_end_test.cc
  LIBS calib::calibration calib::sim calib::feature nlohmann_json::nlohmann_json absl::strings)
