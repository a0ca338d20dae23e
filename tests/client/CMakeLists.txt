# Tests of client/: the library over a fake connection, calibctl as a subprocess, and
# calibd + calibctl as separate processes (integration).
if(NOT TARGET calib::client)
  return()
endif()

find_package(nlohmann_json CONFIG REQUIRED)

calib_add_test(NAME client_test SOURCES client_test.cc LIBS calib::client LABELS service)

add_library(calib_test_process STATIC process.cc test_pki.cc)
target_link_libraries(calib_test_process PUBLIC absl::status absl::statusor absl::strings
                      calib_test_support)
calib_set_warnings(calib_test_process)

calib_add_test(NAME calibctl_offline_test
  SOURCES calibctl_offline_test.cc
  LIBS calib_test_process calib::sim calib::cloud calib::dataset nlohmann_json::nlohmann_json)
target_compile_definitions(calibctl_offline_test PRIVATE
  CALIBCTL_PATH="$<TARGET_FILE:calibctl>")
add_dependencies(calibctl_offline_test calibctl)

if(TARGET calibd)
  # A test binary that runs calibd and calibctl as processes: CALIBD_PATH and CALIBCTL_PATH
  # (tests/client/process_test.h), built after both.
  function(calib_test_runs_calibd target)
    target_compile_definitions(${target} PRIVATE
      CALIBD_PATH="$<TARGET_FILE:calibd>" CALIBCTL_PATH="$<TARGET_FILE:calibctl>")
    add_dependencies(${target} calibd calibctl)
  endfunction()
  # Such a test registered with calib_add_test, labelled grpc_service (the TSan run).
  function(calib_add_calibd_test)
    cmake_parse_arguments(T "" "NAME" "SOURCES;LIBS" ${ARGN})
    calib_add_test(NAME ${T_NAME} SOURCES ${T_SOURCES} LIBS ${T_LIBS} LABELS grpc_service)
    calib_test_runs_calibd(${T_NAME})
  endfunction()

  calib_add_calibd_test(NAME client_integration_test
    SOURCES integration_test.cc
    LIBS calib::client calib_test_process calib::sim calib::cloud
         nlohmann_json::nlohmann_json)
  target_compile_definitions(client_integration_test PRIVATE
    CELL_CONTROLLER_PATH="$<TARGET_FILE:cell_controller>")
  add_dependencies(client_integration_test cell_controller)

  # URDF register + export through calibd and calibctl (urdfdom reloads the export).
  find_package(urdfdom REQUIRED)
  calib_add_calibd_test(NAME client_urdf_integration_test
    SOURCES urdf_integration_test.cc
    LIBS calib::client calib_test_process calib::sim calib::urdf calib::kinematics
         nlohmann_json::nlohmann_json ${urdfdom_LIBRARIES})
  target_include_directories(client_urdf_integration_test SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
  target_compile_definitions(client_urdf_integration_test PRIVATE
    URDF_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/urdf/data")
  # calibctl plan through calibd: plan, drive the simulated arm, upload, calibrate.
  calib_add_calibd_test(NAME client_plan_integration_test
    SOURCES plan_integration_test.cc
    LIBS calib::client calib_test_process calib::sim calib::dataset calib::kinematics calib::base
         nlohmann_json::nlohmann_json)
  # calibctl compensate against calibd (docs/compensation.md).
  calib_add_calibd_test(NAME client_compensation_test
    SOURCES compensation_integration_test.cc
    LIBS calib::client calib_test_process calib::sim calib::kinematics
         nlohmann_json::nlohmann_json)
  # Several markers per pose: simulate --markers, upload, calibrate --marker-offset-mm.
  calib_add_calibd_test(NAME client_markers_test
    SOURCES markers_integration_test.cc
    LIBS calib::client calib_test_process nlohmann_json::nlohmann_json)
  # calibctl verify against calibd (docs/verification.md).
  calib_add_calibd_test(NAME client_verify_test
    SOURCES verify_integration_test.cc
    LIBS calib::client calib_test_process nlohmann_json::nlohmann_json)
  calib_add_calibd_test(NAME client_calibd_process_test
    SOURCES calibd_process_test.cc
    LIBS calib::client calib_test_process calib::sim)
  # calibd on PostgreSQL.
  calib_add_postgres_test(NAME client_postgres_integration
    TARGET client_postgres_integration_test LABEL grpc_service
    SOURCES postgres_integration_test.cc
    LIBS calib_test_process nlohmann_json::nlohmann_json absl::strings)
  calib_test_runs_calibd(client_postgres_integration_test)
  # Two calibd replicas on one PostgreSQL database: takeover after kill -9, cancel and
  # watch through the replica that does not run the job.
  calib_add_postgres_test(NAME client_postgres_replicas
    TARGET client_postgres_replicas_test LABEL grpc_service
    SOURCES postgres_replicas_test.cc
    LIBS calib::client calib::sim calib_test_process absl::strings absl::time)
  calib_test_runs_calibd(client_postgres_replicas_test)
  # TLS, mutual TLS, token roles, SIGHUP reload and audit, end to end (openssl at test time).
  calib_add_calibd_test(NAME client_security_test
    SOURCES security_test.cc
    LIBS calib::client calib_test_process calib::kinematics)
endif()

# The installed package (find_package(calib) -> calib::client) builds a consumer. Not in the
# sanitizer builds: the consumer is an ordinary (unsanitized) project and cannot link a
# sanitized libcalib_client; the plain build (scripts/test.sh, CI's first step) runs it.
if(TARGET cell_controller AND NOT CALIB_SANITIZE)
  add_test(NAME client_package_test
    COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package_test
            -P ${CMAKE_CURRENT_SOURCE_DIR}/package_test.cmake)
  set_tests_properties(client_package_test PROPERTIES TIMEOUT 300)
endif()
