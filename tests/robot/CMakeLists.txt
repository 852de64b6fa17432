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
