find_package(GTest REQUIRED)
include(GoogleTest)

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
