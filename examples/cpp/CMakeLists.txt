# C++ examples of the library API (tests run them).
add_executable(example_hand_level hand_level.cpp)
target_link_libraries(example_hand_level PRIVATE vcmp)
set_target_properties(example_hand_level PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/examples)
if(VCMP_BUILD_TESTS)
  add_test(NAME example_hand_level COMMAND example_hand_level 3)
  set_tests_properties(example_hand_level PROPERTIES PASS_REGULAR_EXPRESSION "independent check: valid" TIMEOUT 120)
endif()
