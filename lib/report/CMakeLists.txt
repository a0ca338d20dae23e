# calib::report: the self-contained HTML report of a calibration job (charts: Vega 5 from
# Debian's libjs-vega, embedded at build time; data: the calib.v1 messages).
find_package(nlohmann_json REQUIRED)
find_package(Protobuf REQUIRED)

# Debian ships Vega as separate UMD modules (no single vega.min.js). These are the ones a
# plain Vega view with the SVG renderer and the data transforms needs; embed_vega.cmake
# wraps each in a CommonJS-style function and writes them into a generated .cc, so the
# library has no run-time file dependency.
set(CALIB_VEGA_DIR "/usr/share/javascript/vega" CACHE PATH "Debian libjs-vega directory")
set(vega_modules util time format loader dataflow scale canvas scenegraph expression
                 selection statistics functions event-selector parser runtime view encode
                 transforms view-transforms)
set(vega_files)
foreach(m ${vega_modules})
  set(f "${CALIB_VEGA_DIR}/vega-${m}.min.js")
  if(NOT EXISTS "${f}")
    message(FATAL_ERROR "calib::report needs ${f} (Debian package libjs-vega): "
                        "run scripts/install-deps.sh")
  endif()
  list(APPEND vega_files "${f}")
endforeach()
string(REPLACE ";" "," vega_modules_csv "${vega_modules}")
set(vega_cc "${CMAKE_CURRENT_BINARY_DIR}/vega_modules.cc")
add_custom_command(
  OUTPUT "${vega_cc}"
  COMMAND ${CMAKE_COMMAND} "-DVEGA_DIR=${CALIB_VEGA_DIR}" "-DMODULES=${vega_modules_csv}"
          "-DOUT=${vega_cc}" -P "${CMAKE_CURRENT_SOURCE_DIR}/embed_vega.cmake"
  DEPENDS ${vega_files} "${CMAKE_CURRENT_SOURCE_DIR}/embed_vega.cmake"
  COMMENT "Embedding Vega (libjs-vega) into the report library"
  VERBATIM)

add_library(calib_report
  src/report.cc
  src/report_options.cc
  src/html.cc
  src/vega_specs.cc
  src/vega_bundle.cc
  src/pose_errors.cc
  src/sections_result.cc
  src/sections_data.cc
  src/sections_job.cc
  "${vega_cc}")
add_library(calib::report ALIAS calib_report)
target_include_directories(calib_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(calib_report PRIVATE CALIB_VERSION="${PROJECT_VERSION}")
target_link_libraries(calib_report
  PUBLIC absl::status absl::statusor absl::time
  PRIVATE calib::proto calib::base calib::kinematics nlohmann_json::nlohmann_json
          protobuf::libprotobuf absl::strings absl::str_format)
calib_set_warnings(calib_report)
