find_package(GTest REQUIRED)
# One test binary per area; VCMP_SHARED_DIR points at ../shared (robots and benchmarks).
get_filename_component(VCMP_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" ABSOLUTE)
function(vcmp_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE vcmp GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE VCMP_SHARED_DIR="${VCMP_SHARED_DIR}" VCMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    VCMP_CLI="$<TARGET_FILE:vcmp_cli>")
  add_test(NAME ${name} COMMAND ${name})
endfunction()
