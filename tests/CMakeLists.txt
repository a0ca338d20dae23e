find_package(GTest REQUIRED)
include(GoogleTest)

# A PostgreSQL test: the GoogleTest binary TARGET (SOURCES, LIBS, calib_test_postgres), run
# whole as one CTest test NAME under scripts/with-postgres.sh (a throwaway cluster), so
# `ctest` and scripts/test.sh cover it; run alone, the binary fails without
# CALIB_TEST_POSTGRES_URL. Labelled LABEL and postgres, and in calib_tests_<LABEL> like the
# calib_add_test binaries with that label (the TSan build builds both labels' targets).
function(calib_add_postgres_test)
  cmake_parse_arguments(P "" "NAME;TARGET;LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${P_TARGET} ${P_SOURCES})
  target_link_libraries(${P_TARGET} PRIVATE ${P_LIBS} calib_test_postgres GTest::gtest
                        GTest::gmock GTest::gtest_main)
  calib_set_warnings(${P_TARGET})
  add_test(NAME ${P_NAME}
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/with-postgres.sh $<TARGET_FILE:${P_TARGET}>)
  set_tests_properties(${P_NAME} PROPERTIES LABELS "${P_LABEL};postgres" TIMEOUT 600)
  set_property(GLOBAL APPEND PROPERTY CALIB_TESTS_LABEL_${P_LABEL} ${P_TARGET})
endfunction()

# tests/ mirrors the source tree: tests/<area>/ holds the tests of lib/<area>, server/,
# client/. Each subdirectory with a CMakeLists.txt is added.
file(GLOB children LIST_DIRECTORIES true RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}"
     "${CMAKE_CURRENT_SOURCE_DIR}/*")
list(SORT children)
foreach(child ${children})
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${child}/CMakeLists.txt")
    add_subdirectory(${child})
  endif()
endforeach()
