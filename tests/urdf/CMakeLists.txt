# calib::urdf: import against the URDF's own transform chain (urdfdom's origins and axes),
# export reloaded with urdfdom. Test URDFs in data/.
find_package(urdfdom REQUIRED)
calib_add_test(NAME urdf_test
  SOURCES urdf_test.cc
  LIBS calib::urdf calib::kinematics calib::base calib_test_support ${urdfdom_LIBRARIES})
target_include_directories(urdf_test SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
target_compile_definitions(urdf_test PRIVATE URDF_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
