cmake_minimum_required(VERSION 3.22)
project(vcmp VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(VCMP_ARCH "native" CACHE STRING "Value for -march (native picks the best the build machine supports)")
set(VCMP_LANES "" CACHE STRING "Default lane width: 16 (AVX-512), 8 (AVX2) or 1 (scalar); empty = best -march allows")
option(VCMP_BUILD_TESTS "Build the tests" ${PROJECT_IS_TOP_LEVEL})
option(VCMP_BUILD_BENCH "Build the micro-benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(VCMP_BUILD_CLI "Build the vcmp command-line tool" ON)
option(VCMP_BUILD_PYTHON "Build the Python module (needs pybind11)" ON)

find_package(xsimd REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(tinyxml2 REQUIRED)
find_package(nlohmann_json REQUIRED)

include(GNUInstallDirs)
set(VCMP_ROBOT_INSTALL_DIR "${CMAKE_INSTALL_FULL_DATADIR}/vcmp/robots")

# Every .cpp under src/ belongs to the library (one folder per concept).
file(GLOB_RECURSE VCMP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(vcmp ${VCMP_SOURCES})
add_library(vcmp::vcmp ALIAS vcmp)
target_compile_features(vcmp PUBLIC cxx_std_20)  # also for projects using the installed package
target_include_directories(vcmp PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Debian's xsimd target links a non-existent "xtl" library; xsimd is header-only under /usr/include.
get_target_property(VCMP_XSIMD_INCLUDE xsimd INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(vcmp SYSTEM PUBLIC $<BUILD_INTERFACE:${VCMP_XSIMD_INCLUDE}>)
target_link_libraries(vcmp PUBLIC Eigen3::Eigen PRIVATE urdfdom::urdfdom_model tinyxml2::tinyxml2 nlohmann_json::nlohmann_json)
if(VCMP_ARCH)
  target_compile_options(vcmp PUBLIC -march=${VCMP_ARCH})
endif()
if(VCMP_LANES)
  target_compile_definitions(vcmp PUBLIC VCMP_DEFAULT_LANES=${VCMP_LANES})
endif()
target_compile_definitions(vcmp PRIVATE
  VCMP_SOURCE_ROBOT_DIR="${CMAKE_CURRENT_SOURCE_DIR}/robots"
  VCMP_INSTALL_ROBOT_DIR="${VCMP_ROBOT_INSTALL_DIR}"
  VCMP_SOURCE_EXAMPLE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/examples"
  VCMP_INSTALL_EXAMPLE_DIR="${CMAKE_INSTALL_FULL_DATADIR}/vcmp/examples")
target_compile_options(vcmp PRIVATE -Wall -Wextra)
set_target_properties(vcmp PROPERTIES POSITION_INDEPENDENT_CODE ON)

option(VCMP_BUILD_BASELINE "Build the OMPL baseline (needs OMPL 1.5)" ON)
if(VCMP_BUILD_BASELINE)
  add_subdirectory(baseline)
endif()

if(VCMP_BUILD_CLI)
  find_package(CLI11 REQUIRED)
  # One file per subcommand under apps/vcmp/, each registering itself (see command.hpp).
  file(GLOB VCMP_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/vcmp/*.cpp)
  add_executable(vcmp_cli ${VCMP_CLI_SOURCES})
  set_target_properties(vcmp_cli PROPERTIES OUTPUT_NAME vcmp)
  target_link_libraries(vcmp_cli PRIVATE vcmp CLI11::CLI11 nlohmann_json::nlohmann_json)
  if(TARGET vcmp_ompl)
    target_link_libraries(vcmp_cli PRIVATE vcmp_ompl)
  endif()
  get_filename_component(VCMP_SHARED_DIR_DEFAULT "${CMAKE_CURRENT_SOURCE_DIR}/../shared" ABSOLUTE)
  target_compile_definitions(vcmp_cli PRIVATE VCMP_TOOLS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/tools"
    VCMP_SHARED_DIR="${VCMP_SHARED_DIR_DEFAULT}")
  install(TARGETS vcmp_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

if(VCMP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
add_subdirectory(examples/cpp)
if(VCMP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(VCMP_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# ---- install and package config ----------------------------------------------------------
install(TARGETS vcmp EXPORT vcmpTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/vcmp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY robots/ DESTINATION ${CMAKE_INSTALL_DATADIR}/vcmp/robots)
install(DIRECTORY examples/ DESTINATION ${CMAKE_INSTALL_DATADIR}/vcmp/examples)
install(EXPORT vcmpTargets NAMESPACE vcmp:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vcmp)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/vcmpConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/vcmpConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vcmp)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/vcmpConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/vcmpConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/vcmpConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vcmp)
