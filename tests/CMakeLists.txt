# One test executable per library; every *_test.cpp of a folder goes into it.
find_package(GTest REQUIRED)
include(GoogleTest)

# Tests find the real snapshots in tests/data (copies of the project's shared/data, so that a clone
# anywhere passes) and the program at build/sphstream.
set(SPHSTREAM_SHARED_DATA ${SPHSTREAM_ROOT}/tests/data)

function(sphstream_test_suite name dir)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cpp)
  if(NOT sources)
    return()
  endif()
  file(GLOB helpers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_fixture.cpp)
  add_executable(${name} ${sources} ${helpers})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # Fixtures write HDF5 files with the C API directly, independent of the project's writers.
  target_include_directories(${name} SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
  target_link_libraries(${name} PRIVATE ${HDF5_C_LIBRARIES})
  target_compile_definitions(${name} PRIVATE
    SPHSTREAM_SHARED_DATA="${SPHSTREAM_SHARED_DATA}"
    SPHSTREAM_BINARY="$<TARGET_FILE:sphstream>")
  set(properties TIMEOUT 600)
  # Sanitizer build: Mesa's llvmpipe leaks from modules it has unloaded by exit (LeakSanitizer
  # then cannot name them, so no suppression matches): leak checks are off for the suites that
  # open a GL context (directly, or through the program); every other suite, and the fuzzers,
  # keep them. Memory errors and undefined behaviour stay fatal everywhere.
  if(SPHSTREAM_SANITIZE AND name MATCHES "^(gl|integration)_tests$")
    list(APPEND properties ENVIRONMENT
         "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:detect_stack_use_after_return=1")
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${properties})
endfunction()

sphstream_test_suite(formats_tests formats sphstream_formats)
sphstream_test_suite(generate_tests generate sphstream_generate)
sphstream_test_suite(runtime_tests runtime sphstream_core sphstream_reference sphstream_generate)
sphstream_test_suite(gl_tests gl sphstream_stream sphstream_gl sphstream_cpu sphstream_reference
                     sphstream_generate sphstream_preprocess)
# The resident-node tests fly over stores built with the preprocess tests' fixtures.
target_sources(gl_tests PRIVATE preprocess/particles_fixture.cpp preprocess/store_build_fixture.cpp)
# The cpu renderer's tests use the GL tests' scenes and metrics (gl_fixture.cpp), never a context.
sphstream_test_suite(cpu_tests cpu sphstream_stream sphstream_cpu sphstream_gl sphstream_reference
                     sphstream_generate)
target_sources(cpu_tests PRIVATE gl/gl_fixture.cpp)
sphstream_test_suite(preprocess_tests preprocess sphstream_preprocess sphstream_generate)
sphstream_test_suite(pager_tests pager sphstream_pager sphstream_preprocess sphstream_generate)
# The pager tests build their stores with the preprocess tests' fixtures.
target_sources(pager_tests PRIVATE preprocess/particles_fixture.cpp
                                   preprocess/store_build_fixture.cpp)
sphstream_test_suite(stream_tests stream sphstream_stream sphstream_preprocess sphstream_generate)
# The frame pipeline's tests build their stores with the preprocess tests' fixtures.
target_sources(stream_tests PRIVATE preprocess/particles_fixture.cpp
                                    preprocess/store_build_fixture.cpp)
sphstream_test_suite(integration_tests integration sphstream_formats sphstream_generate)
if(TARGET integration_tests)
  add_dependencies(integration_tests sphstream)
endif()

# The layering the targets describe holds in the sources, and a program builds against the
# installed package alone and renders as the program does (cmake/sphstream_package.cmake). Not in
# the sanitizer build: the package does not carry its -fsanitize link options.
add_test(NAME Package.LayeringHolds
         COMMAND ${CMAKE_COMMAND} -DROOT=${SPHSTREAM_ROOT} -DLAYERING=${CMAKE_BINARY_DIR}/layering.txt
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/package/layering_check.cmake)
if(NOT SPHSTREAM_SANITIZE)
  add_test(NAME Package.ExampleBuildsAgainstTheInstalledPackage
           COMMAND ${CMAKE_COMMAND} -DBUILD=${CMAKE_BINARY_DIR} -DROOT=${SPHSTREAM_ROOT}
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/package_test
                   -DSNAPSHOT=${SPHSTREAM_SHARED_DATA}/phantom-sedov-t0.1.gadget
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/package/install_and_build.cmake)
  set_tests_properties(Package.ExampleBuildsAgainstTheInstalledPackage PROPERTIES TIMEOUT 600)
endif()

# The Python module's pytest suite (tests/python), against the program it is compared with.
if(TARGET _sphstream)
  add_test(NAME Python.Module
           COMMAND ${SPHSTREAM_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(Python.Module PROPERTIES TIMEOUT 600 ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;SPHSTREAM_BINARY=$<TARGET_FILE:sphstream>;SPHSTREAM_DATA=${SPHSTREAM_SHARED_DATA}")
  # The same suite against the package `pip install --no-build-isolation .` installs.
  add_test(NAME Python.PipInstall
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python/pip_install.sh ${SPHSTREAM_ROOT}
                   ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/pip_install
                   $<TARGET_FILE:sphstream> ${SPHSTREAM_SHARED_DATA})
  set_tests_properties(Python.PipInstall PROPERTIES TIMEOUT 600)
endif()

# The benchmark suite (bench/run.sh) on a small --quick run, checked against its schema.
if(NOT SPHSTREAM_SANITIZE AND SPHSTREAM_PYTHON)
  add_test(NAME Bench.QuickRunMatchesTheSchema
           COMMAND ${SPHSTREAM_PYTHON} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/bench)
  set_tests_properties(Bench.QuickRunMatchesTheSchema PROPERTIES TIMEOUT 600 ENVIRONMENT
    "SPHSTREAM_BUILD=${CMAKE_BINARY_DIR}")
endif()
