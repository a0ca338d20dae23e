# calib::base: what every other target shares: status macros, units, the one
# absl <-> gRPC status conversion (calib::base_grpc, header-only, for server/ and client/),
# safe quoting of untrusted strings, reading and writing whole files (file.h), rotation
# and frame helpers (rotation.h) and TSan-visible synchronisation (sync.h).
add_library(calib_base STATIC src/file.cc src/rotation.cc src/text.cc)
add_library(calib::base ALIAS calib_base)
target_include_directories(calib_base PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(calib_base PUBLIC Eigen3::Eigen absl::status absl::statusor absl::strings absl::time
                                        Threads::Threads)
calib_set_warnings(calib_base)

# Header-only: grpc_status.h. Linking it pulls in gRPC's headers, so only server/ and
# client/ do.
add_library(calib_base_grpc INTERFACE)
add_library(calib::base_grpc ALIAS calib_base_grpc)
target_link_libraries(calib_base_grpc INTERFACE calib::base gRPC::grpc++)
