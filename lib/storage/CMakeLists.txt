# calib::storage: the Store interface of calibd and its backends, SQLite and PostgreSQL
# (SQLite, libpqxx, zstd and zlib only in the sources; zlib reads scans stored before
# zstd).
find_package(SQLite3 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(PQXX REQUIRED IMPORTED_TARGET GLOBAL libpqxx libpq)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET GLOBAL libzstd)

add_library(calib_storage
  src/store.cc
  src/scan_codec.cc
  src/scan_files.cc
  src/sql_connection.cc
  src/sqlite_util.cc
  src/wal_checkpointer.cc
  src/schema.cc
  src/row_codec.cc
  src/sql_store.cc
  src/sqlite_store.cc
  src/postgres_connection.cc
  src/postgres_schema.cc
  src/postgres_store.cc
  src/robots.cc
  src/sessions.cc
  src/captures.cc
  src/jobs.cc
  src/job_leases.cc)
add_library(calib::storage ALIAS calib_storage)
target_include_directories(calib_storage PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(calib_storage
  PUBLIC absl::status absl::statusor absl::strings
  PRIVATE calib::base SQLite::SQLite3 PkgConfig::PQXX PkgConfig::ZSTD ZLIB::ZLIB absl::str_format absl::time)
calib_set_warnings(calib_storage)
