# calib::storage: the SQLite store of calibd (SQLite and zlib only in the sources).
find_package(SQLite3 REQUIRED)
find_package(ZLIB REQUIRED)

add_library(calib_storage src/store.cc src/scan_codec.cc)
add_library(calib::storage ALIAS calib_storage)
target_include_directories(calib_storage PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(calib_storage
  PUBLIC absl::status absl::statusor
  PRIVATE SQLite::SQLite3 ZLIB::ZLIB absl::strings absl::str_format absl::time
          absl::synchronization)
calib_set_warnings(calib_storage)
