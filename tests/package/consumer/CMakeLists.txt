# A project that uses an installed vcmp through find_package (built by tests/package/run.sh).
cmake_minimum_required(VERSION 3.22)
project(vcmp_consumer CXX)
find_package(vcmp REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE vcmp::vcmp)
