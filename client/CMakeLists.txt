# client/: calib::client (the thin C++ client library, installable with a CMake package
# config), calibctl (the CLI) and examples/.
#
# calib::client is a SHARED library: the generated calib.v1 message code, gRPC and the
# scan reader are linked into it privately, so an installed consumer needs only the
# library, its header, the calib/v1/*.pb.h message headers, protobuf and Abseil.
# (Inside this build, do not link calib::proto next to calib::client in one binary: the
# messages would be registered twice.)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(yaml-cpp CONFIG REQUIRED)
find_package(Protobuf REQUIRED)

if(TARGET calib::proto)
  get_target_property(CALIB_PROTO_GEN_DIR calib_proto INTERFACE_INCLUDE_DIRECTORIES)

  add_library(calib_client SHARED
    src/client.cc
    src/grpc_connection.cc)
  add_library(calib::client ALIAS calib_client)
  set_target_properties(calib_client PROPERTIES
    OUTPUT_NAME calib_client
    VERSION ${PROJECT_VERSION}
    SOVERSION ${PROJECT_VERSION_MAJOR}
    EXPORT_NAME client)
  target_include_directories(calib_client
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
           $<INSTALL_INTERFACE:include>)
  target_include_directories(calib_client SYSTEM
    PUBLIC $<BUILD_INTERFACE:${CALIB_PROTO_GEN_DIR}>)
  target_link_libraries(calib_client
    PUBLIC absl::status absl::statusor absl::time absl::span protobuf::libprotobuf
    PRIVATE calib::proto calib::base calib::base_grpc calib::cloud absl::strings absl::str_format)
  calib_set_warnings(calib_client)

  # calibctl
  add_executable(calibctl
    calibctl/main.cc
    calibctl/output.cc
    calibctl/service_common.cc
    calibctl/job_output.cc
    calibctl/feature_proto.cc
    calibctl/estimate_cmd.cc
    calibctl/health_cmd.cc
    calibctl/robots_cmds.cc
    calibctl/sessions_cmds.cc
    calibctl/captures_cmds.cc
    calibctl/upload_cmd.cc
    calibctl/jobs_cmds.cc
    calibctl/compensate_cmd.cc
    calibctl/verify_cmd.cc
    calibctl/simulate_cmds.cc
    calibctl/plan_cmd.cc)
  target_link_libraries(calibctl PRIVATE
    calib::client calib::base calib::feature calib::cloud calib::dataset calib::sim
    calib::kinematics calib::urdf
    CLI11::CLI11 nlohmann_json::nlohmann_json yaml-cpp absl::strings absl::str_format)
  calib_set_warnings(calibctl)

  # The example a cell integrator starts from.
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/examples/cell_controller.cc)
    add_executable(cell_controller examples/cell_controller.cc)
    target_link_libraries(cell_controller PRIVATE calib::client)
    calib_set_warnings(cell_controller)
  endif()

  # --- install + package config (find_package(calib COMPONENTS client)) ------------
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  # Everything here is in the install component "client":
  #   cmake --install build --component client --prefix /opt/calib
  install(TARGETS calib_client EXPORT calibClientTargets COMPONENT client
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
    INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(TARGETS calibctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT client)
  install(FILES include/calib/client/client.h COMPONENT client
    DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/calib/client)
  foreach(stem common robot session capture job planning compensation)
    install(FILES ${CALIB_PROTO_GEN_DIR}/calib/v1/${stem}.pb.h COMPONENT client
      DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/calib/v1)
  endforeach()
  install(FILES examples/cell_controller.cc COMPONENT client
    DESTINATION ${CMAKE_INSTALL_DATADIR}/calib/examples)
  install(EXPORT calibClientTargets NAMESPACE calib:: COMPONENT client
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/calib)
  configure_package_config_file(cmake/calibConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/calibConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/calib)
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/calibConfigVersion.cmake
    VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/calibConfig.cmake
    ${CMAKE_CURRENT_BINARY_DIR}/calibConfigVersion.cmake COMPONENT client
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/calib)
endif()
