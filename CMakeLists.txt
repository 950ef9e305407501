# sphstream: out-of-core streaming volume renderer for SPH data (Fraedrich et al. 2010).
# Libraries with one-way dependencies: preprocess -> formats <- runtime; the program in apps/ is a
# thin layer of subcommands over them.
cmake_minimum_required(VERSION 3.25)
project(sphstream VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SPHSTREAM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SPHSTREAM_BUILD_BENCH "Build the Google Benchmark suite" ON)

add_compile_options(-Wall -Wextra)
# The Python module (python/) links the static libraries into a shared object.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
option(SPHSTREAM_BUILD_PYTHON "Build the Python module (python/; needs pybind11-dev)" ON)

# The sanitizer build of CI (scripts/test.sh, build-asan/): every library, test and program with
# AddressSanitizer and UndefinedBehaviorSanitizer, any undefined behaviour fatal. With clang,
# SPHSTREAM_BUILD_FUZZ adds the libFuzzer targets of fuzz/ and coverage instrumentation for them.
option(SPHSTREAM_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(SPHSTREAM_BUILD_FUZZ "Build the libFuzzer targets (clang; implies SPHSTREAM_SANITIZE)" OFF)
if(SPHSTREAM_BUILD_FUZZ)
  set(SPHSTREAM_SANITIZE ON)
endif()
if(SPHSTREAM_SANITIZE)
  set(sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined)
  add_compile_options(${sanitizers} -fno-omit-frame-pointer)
  add_link_options(${sanitizers})
  add_compile_definitions(SPHSTREAM_SANITIZED=1)
  if(SPHSTREAM_BUILD_FUZZ)
    add_compile_options(-fsanitize=fuzzer-no-link)
  endif()
endif()

find_package(PkgConfig REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(TBB REQUIRED)
find_package(glm REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(fmt REQUIRED)
find_package(PNG REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp REQUIRED)

# Every library includes from the repository root: #include "formats/particle_batch.h". Installed,
# each library's headers have an include root of their own (cmake/sphstream_package.cmake).
include(GNUInstallDirs)
set(SPHSTREAM_ROOT ${CMAKE_CURRENT_SOURCE_DIR})
set(SPHSTREAM_INCLUDE $<BUILD_INTERFACE:${SPHSTREAM_ROOT}>)

# A library of every .cpp in the calling folder. (While a folder is still empty - during
# bring-up - it is an INTERFACE library so that configuring never fails.)
function(sphstream_library name)
  cmake_parse_arguments(ARG "" "" "PUBLIC;PRIVATE" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  if(sources)
    add_library(${name} STATIC ${sources})
    target_include_directories(${name} PUBLIC ${SPHSTREAM_INCLUDE})
    target_link_libraries(${name} PUBLIC ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE})
  else()
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${SPHSTREAM_INCLUDE})
    target_link_libraries(${name} INTERFACE ${ARG_PUBLIC})
  endif()
endfunction()

add_subdirectory(formats)
add_subdirectory(preprocess)
add_subdirectory(runtime)
add_subdirectory(generate)
add_subdirectory(apps/sphstream)
include(cmake/sphstream_package.cmake)
# Not under the sanitizers: an instrumented module cannot load into an uninstrumented Python.
if(SPHSTREAM_BUILD_PYTHON AND NOT SPHSTREAM_SANITIZE)
  add_subdirectory(python)
endif()

if(SPHSTREAM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SPHSTREAM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(SPHSTREAM_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
