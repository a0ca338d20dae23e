# calibd: the gRPC service. calib_server_lib holds everything but main() so that tests can
# run the server in process.
find_package(gRPC CONFIG REQUIRED)
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)

add_subdirectory(auth)

add_library(calib_server_lib STATIC
  config.cc
  convert.cc
  job_runner.cc
  robot_registry.cc
  server.cc
  services.cc
  status_convert.cc)
target_include_directories(calib_server_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(calib_server_lib
  PUBLIC calib::proto calib::storage calib::feature calib::cloud calib::kinematics
         calib::calibration gRPC::grpc++ gRPC::grpc++_reflection spdlog::spdlog
         absl::status absl::statusor absl::strings absl::str_format absl::synchronization
         absl::time
  PRIVATE CLI11::CLI11 yaml-cpp)
calib_set_warnings(calib_server_lib)

add_executable(calibd main.cc)
target_link_libraries(calibd PRIVATE calib_server_lib)
calib_set_warnings(calibd)
install(TARGETS calibd RUNTIME DESTINATION bin)
