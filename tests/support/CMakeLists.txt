# Helpers shared by the tests of several areas (header-only, no GoogleTest needed):
# #include "support/...". bench/ includes them by path (it builds without tests/).
add_library(calib_test_support INTERFACE)
target_include_directories(calib_test_support INTERFACE ${PROJECT_SOURCE_DIR}/tests)
