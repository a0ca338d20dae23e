# calib::proto: the calib.v1 gRPC API (C++ messages + gRPC stubs), plus the vendored
# grpc.health.v1 protocol so that clients get Health stubs.
#
# Debian 12 ships no protobuf CMake config, so protoc is found through CMake's FindProtobuf
# module and the gRPC plugin with find_program; gRPC itself has a CMake config.
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_program(CALIB_GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)

set(CALIB_PROTO_FILES
    calib/v1/common.proto
    calib/v1/robot.proto
    calib/v1/session.proto
    calib/v1/capture.proto
    calib/v1/job.proto
    calib/v1/planning.proto
    calib/v1/compensation.proto
    grpc/health/v1/health.proto)

set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${gen_dir})
set(gen_srcs)
set(gen_hdrs)
foreach(proto ${CALIB_PROTO_FILES})
  string(REGEX REPLACE "\\.proto$" "" stem ${proto})
  set(outs ${gen_dir}/${stem}.pb.cc ${gen_dir}/${stem}.pb.h
           ${gen_dir}/${stem}.grpc.pb.cc ${gen_dir}/${stem}.grpc.pb.h)
  add_custom_command(
    OUTPUT ${outs}
    COMMAND ${Protobuf_PROTOC_EXECUTABLE}
            --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
            --proto_path=${Protobuf_INCLUDE_DIRS}
            --cpp_out=${gen_dir}
            --grpc_out=${gen_dir}
            --plugin=protoc-gen-grpc=${CALIB_GRPC_CPP_PLUGIN}
            ${CMAKE_CURRENT_SOURCE_DIR}/${proto}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${proto} ${CALIB_GRPC_CPP_PLUGIN}
    COMMENT "protoc ${proto}"
    VERBATIM)
  list(APPEND gen_srcs ${gen_dir}/${stem}.pb.cc ${gen_dir}/${stem}.grpc.pb.cc)
  list(APPEND gen_hdrs ${gen_dir}/${stem}.pb.h ${gen_dir}/${stem}.grpc.pb.h)
endforeach()

# Generated code is not held to the project's warning flags.
add_library(calib_proto STATIC ${gen_srcs} ${gen_hdrs})
add_library(calib::proto ALIAS calib_proto)
# protoc output defines the same file-level names in every .pb.cc: never batched.
set_target_properties(calib_proto PROPERTIES UNITY_BUILD OFF)
target_include_directories(calib_proto SYSTEM PUBLIC ${gen_dir})
target_link_libraries(calib_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)

# The .proto files, for tools (grpcurl -import-path, docs).
set(CALIB_PROTO_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "calib .proto root")
