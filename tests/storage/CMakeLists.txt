find_package(SQLite3 REQUIRED)
find_package(ZLIB REQUIRED)  # the codec test reads the stream with plain zlib
# The storage tests: the scan codec, the Store contract suite (store_contract_test.cc,
# run against every backend by that backend's file) and the SQLite backend.
calib_add_test(NAME storage_test
               SOURCES scan_codec_test.cc store_contract_test.cc sqlite_store_test.cc
                       storage_test_util.cc
               LIBS calib::storage SQLite::SQLite3 ZLIB::ZLIB absl::strings calib_test_support
               LABELS service)
target_compile_definitions(storage_test
  PRIVATE CALIB_STORAGE_TESTDATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/testdata")
