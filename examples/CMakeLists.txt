# Programs built against the installed package, as a user's would be:
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=<install prefix>
# (tests/package/install_and_build.cmake does this on every test run).
cmake_minimum_required(VERSION 3.25)
project(sphstream_examples LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(sphstream 0.1 REQUIRED)

add_executable(column_image column_image/main.cpp)
target_link_libraries(column_image PRIVATE sphstream::runtime)
