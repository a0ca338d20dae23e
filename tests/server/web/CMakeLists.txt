# Tests of server/web (the read-only web view). server_web_test: pages and routing without
# sockets (an in-memory store).
find_package(nlohmann_json REQUIRED)
calib_add_test(NAME server_web_test SOURCES pages_test.cc web_view_test.cc
               LIBS calib_server_web calib_server_test_util calib::report calib::proto
                    nlohmann_json::nlohmann_json)

# calibd with its web view over real sockets: pages, report, tokens, TLS (openssl at test
# time, tests/client/test_pki), mutual TLS. Debian's cpp-httplib as the client.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB_TEST REQUIRED IMPORTED_TARGET cpp-httplib)
if(TARGET calib_test_process)
  calib_add_test(NAME server_web_http_test SOURCES http_test.cc
                 LIBS calib_server_lib calib_server_test_util calib_test_process
                      PkgConfig::HTTPLIB_TEST nlohmann_json::nlohmann_json
                 LABELS grpc_service)
endif()

# The web view in headless Chromium (Debian's chromium; FAILS when it is missing, like
# report_browser_test), with the report fixture's calibration through calibd.
if(TARGET calib_test_chromium)
  calib_add_test(NAME server_web_browser_test SOURCES browser_test.cc
                 LIBS calib_server_lib calib_server_test_util calib_test_chromium
                      calib_test_served_report absl::strings
                 LABELS grpc_service)
  target_compile_definitions(server_web_browser_test
    PRIVATE CALIB_WEB_OUT_DIR="${CMAKE_CURRENT_BINARY_DIR}")
endif()
