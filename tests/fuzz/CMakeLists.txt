# Fuzz targets. Each is a libFuzzer entry point (LLVMFuzzerTestOneInput) over one parser
# that takes untrusted bytes. Two ways to build them:
#  - CALIB_FUZZ=ON (clang): real libFuzzer binaries, `scripts/fuzz.sh` runs each for a
#    bounded time on a copy of its seed corpus;
#  - otherwise: linked with file_driver.cc, a main() that feeds every file of the seed
#    corpus (corpus/<name>/) and of regressions/<name>/ (inputs that once crashed) to the
#    target once. These run as ordinary CTest tests in every build, so a crash found by the
#    fuzzer becomes a regression test by dropping the input into regressions/<name>/.
function(calib_add_fuzz_target name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS;DEFINES" ${ARGN})
  add_executable(fuzz_${name} ${F_SOURCES})
  target_link_libraries(fuzz_${name} PRIVATE ${F_LIBS})
  target_compile_definitions(fuzz_${name} PRIVATE ${F_DEFINES})
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR})
  calib_set_warnings(fuzz_${name})
  if(CALIB_FUZZ)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(fuzz_${name} PRIVATE file_driver.cc)
    add_test(NAME fuzz_corpus.${name}
             COMMAND fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
                     ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    set_tests_properties(fuzz_corpus.${name} PROPERTIES TIMEOUT 300)
  endif()
endfunction()

calib_add_fuzz_target(scan_ply SOURCES fuzz_scan.cc LIBS calib::cloud DEFINES CALIB_FUZZ_FORMAT=kPly)
calib_add_fuzz_target(scan_pcd SOURCES fuzz_scan.cc LIBS calib::cloud DEFINES CALIB_FUZZ_FORMAT=kPcd)
calib_add_fuzz_target(scan_xyz SOURCES fuzz_scan.cc LIBS calib::cloud DEFINES CALIB_FUZZ_FORMAT=kXyz)
calib_add_fuzz_target(model_yaml SOURCES fuzz_model.cc LIBS calib::kinematics DEFINES CALIB_FUZZ_YAML=1)
calib_add_fuzz_target(model_json SOURCES fuzz_model.cc LIBS calib::kinematics DEFINES CALIB_FUZZ_YAML=0)
calib_add_fuzz_target(dataset SOURCES fuzz_dataset.cc LIBS calib::dataset)
if(TARGET calib_server_core)
  calib_add_fuzz_target(config_yaml SOURCES fuzz_config.cc LIBS calib_server_core)
  calib_add_fuzz_target(upload SOURCES fuzz_upload.cc LIBS calib_server_core)
endif()
