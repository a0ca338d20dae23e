# calib_set_warnings(<target>): strict warnings for project code. Third-party headers are
# found through imported targets, whose include directories CMake marks SYSTEM, so their
# warnings do not fail our build.
function(calib_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow
                                           -Wnon-virtual-dtor -Wold-style-cast
                                           -Wno-deprecated-declarations)
  if(CALIB_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# calib_add_library(<area> SOURCES <files...> [PUBLIC <targets...>] [PRIVATE <targets...>]):
# the library of lib/<area>: target calib_<area>, alias calib::<area>, public headers in
# include/, strict warnings.
function(calib_add_library area)
  cmake_parse_arguments(L "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(calib_${area} ${L_SOURCES})
  add_library(calib::${area} ALIAS calib_${area})
  target_include_directories(calib_${area} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(calib_${area} PUBLIC ${L_PUBLIC} PRIVATE ${L_PRIVATE})
  calib_set_warnings(calib_${area})
endfunction()

# calib_add_test(NAME <name> SOURCES <files...> LIBS <targets...> [LABELS <labels...>]):
# one GoogleTest binary, registered with CTest test by test (gtest_discover_tests). LABELS
# become CTest labels of every test of the binary (`ctest -L service`: the concurrent
# service tests that scripts/sanitize.sh tsan runs).
function(calib_add_test)
  cmake_parse_arguments(T "" "NAME" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gmock GTest::gtest_main)
  calib_set_warnings(${T_NAME})
  set(properties TIMEOUT 600)
  if(T_LABELS)
    list(APPEND properties LABELS "${T_LABELS}")
    # calib_tests_<label> builds every test binary with that label (scripts/sanitize.sh
    # builds calib_tests_service for the TSan run): see the end of the top-level CMakeLists.
    foreach(label ${T_LABELS})
      set_property(GLOBAL APPEND PROPERTY CALIB_TESTS_LABEL_${label} ${T_NAME})
    endforeach()
  endif()
  gtest_discover_tests(${T_NAME} DISCOVERY_TIMEOUT 60 PROPERTIES ${properties})
endfunction()
