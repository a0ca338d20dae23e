# Helpers shared by the tests of several areas (header-only): #include "support/...".
add_library(calib_test_support INTERFACE)
target_include_directories(calib_test_support INTERFACE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(calib_test_support INTERFACE GTest::gtest)
