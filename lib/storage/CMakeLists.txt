# calib::storage: the Store interface of calibd and its SQLite backend (SQLite and zlib
# only in the sources).
find_package(SQLite3 REQUIRED)
find_package(ZLIB REQUIRED)

add_library(calib_storage
  src/store.cc
  src/scan_codec.cc
  src/sqlite_util.cc
  src/schema.cc
  src/row_codec.cc
  src/sqlite_store.cc
  src/robots.cc
  src/sessions.cc
  src/captures.cc
  src/jobs.cc)
add_library(calib::storage ALIAS calib_storage)
target_include_directories(calib_storage PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(calib_storage
  PUBLIC absl::status absl::statusor absl::strings
  PRIVATE calib::base SQLite::SQLite3 ZLIB::ZLIB absl::str_format absl::time)
calib_set_warnings(calib_storage)
