find_package(GTest REQUIRED)
# One test binary per area (tests/<area>/*.cpp -> test_<area>), mirroring src/.
# VCMP_SHARED_DIR points at ../shared (robots and benchmarks, read at run time).
get_filename_component(VCMP_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" ABSOLUTE)
function(vcmp_test area)
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/${area}/*.cpp)
  if(NOT sources)
    return()
  endif()
  set(name test_${area})
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE vcmp GTest::gtest GTest::gtest_main ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/${area} ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE VCMP_SHARED_DIR="${VCMP_SHARED_DIR}" VCMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    VCMP_CLI="$<TARGET_FILE:vcmp_cli>")
  add_dependencies(${name} vcmp_cli)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "VCMP_SHARED_DIR=${VCMP_SHARED_DIR}" TIMEOUT 600)
endfunction()

# Each area's folder may hold a CMakeLists.txt that calls vcmp_test(<area> <extra libs>);
# otherwise the area is built with the library alone.
foreach(area robot collision constraint planning io whole_body bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  else()
    vcmp_test(${area})
  endif()
endforeach()

# The installed package works for another CMake project (find_package(vcmp)).
add_test(NAME test_package COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/run.sh ${PROJECT_BINARY_DIR})
set_tests_properties(test_package PROPERTIES TIMEOUT 600)
