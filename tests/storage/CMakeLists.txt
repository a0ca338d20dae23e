find_package(SQLite3 REQUIRED)
calib_add_test(NAME storage_test SOURCES store_test.cc
               LIBS calib::storage SQLite::SQLite3 absl::strings)
