# The report library's tests. report_test / report_internals_test run anywhere;
# report_browser_test drives headless Chromium (Debian's `chromium`, installed by
# scripts/install-deps.sh) and FAILS when it is missing. The real-run fixture uses the
# server's own proto conversion (calib_server_lib) so the report sees what GetJob returns;
# the browser test also fetches a report from an in-process calibd (served_report.*).
find_package(nlohmann_json REQUIRED)
add_library(report_test_fixture STATIC fixture.cc)
target_link_libraries(report_test_fixture
  PUBLIC calib::report calib::proto calib::sim calib::cloud
  PRIVATE calib_server_lib calib::feature calib::calibration calib::kinematics
          calib::base GTest::gtest)
calib_set_warnings(report_test_fixture)

calib_add_test(NAME report_test SOURCES report_test.cc LIBS report_test_fixture absl::strings)

calib_add_test(NAME report_internals_test SOURCES internals_test.cc
               LIBS report_test_fixture calib::kinematics nlohmann_json::nlohmann_json)
target_include_directories(report_internals_test PRIVATE ${PROJECT_SOURCE_DIR}/lib/report/src)

# Headless Chromium driver, shared with the web view's browser test (tests/server/web).
add_library(calib_test_chromium STATIC chromium.cc)
target_include_directories(calib_test_chromium PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(calib_test_chromium PUBLIC absl::status absl::statusor PRIVATE absl::strings)
calib_set_warnings(calib_test_chromium)

# The served report (an in-process calibd run), shared with the web view's browser test.
add_library(calib_test_served_report STATIC served_report.cc)
target_include_directories(calib_test_served_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(calib_test_served_report
  PUBLIC calib::proto absl::status absl::statusor
  PRIVATE report_test_fixture calib_server_lib calib::base_grpc absl::strings spdlog::spdlog)
calib_set_warnings(calib_test_served_report)

calib_add_test(NAME report_browser_test SOURCES browser_test.cc
               LIBS report_test_fixture calib_test_chromium calib_test_served_report
                    calib_server_lib calib::sim absl::strings
               LABELS grpc_service)
target_compile_definitions(report_browser_test
  PRIVATE CALIB_REPORT_OUT_DIR="${CMAKE_CURRENT_BINARY_DIR}")
