find_package(SQLite3 REQUIRED)
find_package(ZLIB REQUIRED)  # the codec test reads the stored formats with plain zlib and
                             # zstd (PkgConfig::ZSTD, from lib/storage)
# The storage tests: the scan codec, the Store contract suite (store_contract_test.cc,
# run against every backend by that backend's file) and the backends.
calib_add_test(NAME storage_test
               SOURCES scan_codec_test.cc store_contract_test.cc store_contract_leases_test.cc
                       sqlite_store_test.cc scan_files_test.cc
                       storage_test_util.cc
               LIBS calib::storage calib::base SQLite::SQLite3 ZLIB::ZLIB PkgConfig::ZSTD absl::strings calib_test_support
               LABELS service)
target_compile_definitions(storage_test
  PRIVATE CALIB_STORAGE_TESTDATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/testdata")

# The PostgreSQL backend, with the same contract suite.
calib_add_postgres_test(NAME storage_postgres TARGET storage_postgres_test LABEL service
  SOURCES postgres_store_test.cc store_contract_test.cc store_contract_leases_test.cc
          storage_test_util.cc
  LIBS calib::storage calib::base SQLite::SQLite3 absl::strings calib_test_support)
