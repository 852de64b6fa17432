# Python module `vcmp` (pybind11 + numpy), a thin front end over the library.
if(NOT DEFINED PYTHON_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(PYTHON_EXECUTABLE /usr/bin/python3)  # Debian's interpreter, which has numpy and matplotlib
endif()
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "pybind11 not found: Python module not built")
  return()
endif()
file(GLOB VCMP_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
pybind11_add_module(vcmp_python ${VCMP_PY_SOURCES})
set_target_properties(vcmp_python PROPERTIES OUTPUT_NAME vcmp LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(vcmp_python PRIVATE vcmp)
if(VCMP_BUILD_TESTS)
  add_test(NAME test_python COMMAND ${PYTHON_EXECUTABLE} -m unittest discover -s ${PROJECT_SOURCE_DIR}/tests/python -v)
  set_tests_properties(test_python PROPERTIES ENVIRONMENT
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python;VCMP_SHARED_DIR=${PROJECT_SOURCE_DIR}/../shared")
endif()
