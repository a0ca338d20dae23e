# Sanitizer and fuzzing builds (their own build folders; see scripts/sanitize.sh and
# scripts/fuzz.sh).
#
#   -DCALIB_SANITIZE=address,undefined   ASan + UBSan on every project target
#   -DCALIB_SANITIZE=thread              TSan
#   -DCALIB_FUZZ=ON                      libFuzzer targets (needs clang); without it the
#                                        fuzz targets are still built with a small file
#                                        driver and run their corpus as regression tests
set(CALIB_SANITIZE "" CACHE STRING "Sanitizers for project code, e.g. address,undefined or thread")
option(CALIB_FUZZ "Build the libFuzzer targets (clang only)" OFF)

if(CALIB_SANITIZE)
  # Errors abort (a UBSan finding fails the test instead of printing and going on).
  # -g1: line tables only, enough for symbolized reports (file:line per frame) and much
  # cheaper to compile than full debug info (CI builds two sanitizer trees on 2 cores).
  add_compile_options(-fsanitize=${CALIB_SANITIZE} -fno-omit-frame-pointer
                      -fno-sanitize-recover=all -g1)
  add_link_options(-fsanitize=${CALIB_SANITIZE})
endif()

if(CALIB_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CALIB_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Coverage instrumentation for everything; the fuzz executables add -fsanitize=fuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
