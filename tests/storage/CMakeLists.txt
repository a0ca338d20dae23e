find_package(SQLite3 REQUIRED)
find_package(ZLIB REQUIRED)  # the codec test reads the stored formats with plain zlib and
                             # zstd (PkgConfig::ZSTD, from lib/storage)
# The storage tests: the scan codec, the Store contract suite (store_contract_test.cc,
# run against every backend by that backend's file) and the backends.
calib_add_test(NAME storage_test
               SOURCES scan_codec_test.cc store_contract_test.cc store_contract_leases_test.cc
                       sqlite_store_test.cc
                       storage_test_util.cc
               LIBS calib::storage SQLite::SQLite3 ZLIB::ZLIB PkgConfig::ZSTD absl::strings calib_test_support
               LABELS service)
target_compile_definitions(storage_test
  PRIVATE CALIB_STORAGE_TESTDATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/testdata")

# The PostgreSQL backend, with the same contract suite. One CTest test runs the whole
# binary under scripts/with-postgres.sh (a throwaway cluster), so `ctest` and
# scripts/test.sh cover it; run alone, the binary fails without CALIB_TEST_POSTGRES_URL.
add_executable(storage_postgres_test
  postgres_store_test.cc store_contract_test.cc store_contract_leases_test.cc
  storage_test_util.cc)
target_link_libraries(storage_postgres_test PRIVATE calib::storage calib::base SQLite::SQLite3
  absl::strings calib_test_support calib_test_postgres GTest::gtest GTest::gmock GTest::gtest_main)
calib_set_warnings(storage_postgres_test)
add_test(NAME storage_postgres
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/with-postgres.sh
                 $<TARGET_FILE:storage_postgres_test>)
set_tests_properties(storage_postgres PROPERTIES LABELS "service;postgres" TIMEOUT 600)
# In calib_tests_service (the TSan build) like the calib_add_test binaries labelled service.
set_property(GLOBAL APPEND PROPERTY CALIB_TESTS_LABEL_service storage_postgres_test)
