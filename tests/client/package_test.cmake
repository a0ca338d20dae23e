# The installed calib::client package works for a consumer: installs the build tree into
# a temporary prefix (component "client"), configures and builds client/examples/cell_controller.cc as an
# outside project with find_package(calib), and runs it (usage: exit code 2).
# cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... -P package_test.cmake
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}/consumer")
execute_process(COMMAND "${CMAKE_COMMAND}" --install "${BUILD_DIR}" --component client
                        --prefix "${WORK_DIR}/prefix"
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed: ${rc}")
endif()
foreach(f lib/cmake/calib/calibConfig.cmake include/calib/client/client.h
          include/calib/v1/job.pb.h)
  if(NOT EXISTS "${WORK_DIR}/prefix/${f}")
    message(FATAL_ERROR "not installed: ${f}")
  endif()
endforeach()
file(WRITE "${WORK_DIR}/consumer/CMakeLists.txt" "
cmake_minimum_required(VERSION 3.25)
project(consumer CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(calib 0.1 REQUIRED)
add_executable(my_cell \"${SOURCE_DIR}/client/examples/cell_controller.cc\")
target_link_libraries(my_cell PRIVATE calib::client)
")
execute_process(COMMAND "${CMAKE_COMMAND}" -S "${WORK_DIR}/consumer" -B "${WORK_DIR}/build"
                        "-DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix" -DCMAKE_BUILD_TYPE=Release
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "consumer configure failed:\n${out}\n${err}")
endif()
execute_process(COMMAND "${CMAKE_COMMAND}" --build "${WORK_DIR}/build"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "consumer build failed:\n${out}\n${err}")
endif()
execute_process(COMMAND "${WORK_DIR}/build/my_cell" RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "usage: cell_controller")
  message(FATAL_ERROR "consumer binary: exit ${rc}, stderr '${err}' (expected usage, exit 2)")
endif()
file(REMOVE_RECURSE "${WORK_DIR}")
message(STATUS "installed calib::client package builds and runs a consumer")
