# server/auth: calibd's token authentication core (token file, hashing, per-method policy,
# the Authorizer). gRPC-free; the gRPC glue (auth_interceptor.cc) is part of
# calib_server_lib.
find_package(OpenSSL REQUIRED)
find_package(yaml-cpp REQUIRED)

add_library(calib_server_auth STATIC
  authorizer.cc
  exposure.cc
  policy.cc
  sha256.cc
  tls_files.cc
  token_file.cc)
target_include_directories(calib_server_auth PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(calib_server_auth
  PUBLIC absl::status absl::statusor absl::strings absl::synchronization absl::flat_hash_map
         absl::span
  PRIVATE calib::base OpenSSL::Crypto yaml-cpp absl::flat_hash_set)
calib_set_warnings(calib_server_auth)
