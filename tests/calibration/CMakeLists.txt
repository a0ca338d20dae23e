find_package(nlohmann_json REQUIRED)
calib_add_test(NAME calibration_test
  SOURCES calibrate_test.cc identifiability_test.cc errors_test.cc
  LIBS calib::calibration calib::sim nlohmann_json::nlohmann_json)
