# Helpers shared by the tests of several areas (header-only, no GoogleTest needed):
# #include "support/...". bench/ includes them by path (it builds without tests/).
add_library(calib_test_support INTERFACE)
target_include_directories(calib_test_support INTERFACE ${PROJECT_SOURCE_DIR}/tests)

# Throwaway PostgreSQL databases in the cluster of scripts/with-postgres.sh (libpqxx).
add_library(calib_test_postgres STATIC postgres_test_db.cc)
target_link_libraries(calib_test_postgres
  PUBLIC calib_test_support absl::status absl::statusor PRIVATE PkgConfig::PQXX absl::strings)
calib_set_warnings(calib_test_postgres)
