# Reference tests for models and kinematics: KDL (poses, Jacobians), DART (centre of mass).
# kdl_parser's CMake config drags in ROS's ament tooling, so its library is found directly.
find_package(orocos_kdl REQUIRED)
find_library(VCMP_KDL_PARSER_LIB kdl_parser REQUIRED)
find_path(VCMP_KDL_PARSER_INCLUDE kdl_parser/kdl_parser.hpp REQUIRED)
find_package(DART 6 REQUIRED COMPONENTS utils-urdf CONFIG)
find_package(tinyxml2 REQUIRED)
vcmp_test(robot ${VCMP_KDL_PARSER_LIB} ${orocos_kdl_LIBRARIES} dart dart-utils-urdf tinyxml2::tinyxml2 urdfdom::urdfdom_model)
if(TARGET test_robot)
  target_include_directories(test_robot SYSTEM PRIVATE ${VCMP_KDL_PARSER_INCLUDE} ${orocos_kdl_INCLUDE_DIRS})
endif()
# Debian's DART is built for baseline x86-64 (16-byte Eigen alignment); with -march=native Eigen
# would align its fixed-size members to 64 bytes and DART's classes would differ in layout.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/test_com_dart.cpp PROPERTIES COMPILE_DEFINITIONS EIGEN_MAX_ALIGN_BYTES=16)
