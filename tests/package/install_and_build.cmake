# Installs the build into a fresh prefix, configures and builds examples/ against that package
# alone (find_package(sphstream)), runs the column_image example on a real snapshot, and checks
# its image against `sphstream render` of the same camera: the installed library renders as the
# program does. Usage (ctest): cmake -DBUILD=<build> -DROOT=<source> -DWORK=<scratch>
#   -DSNAPSHOT=<file> -P install_and_build.cmake
cmake_minimum_required(VERSION 3.25)
file(REMOVE_RECURSE ${WORK})
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    string(REPLACE ";" " " cmd "${ARGN}")
    message(FATAL_ERROR "${cmd}: exit ${rc}\n${out}\n${err}")
  endif()
  set(out "${out}" PARENT_SCOPE)
endfunction()

run(${CMAKE_COMMAND} --install ${BUILD} --prefix ${WORK}/prefix)
foreach(f lib/cmake/sphstream/sphstreamConfig.cmake bin/sphstream
          include/sphstream/stream/runtime/stream/frame_pipeline.h
          include/sphstream/formats/formats/particle_batch.h)
  if(NOT EXISTS ${WORK}/prefix/${f})
    message(FATAL_ERROR "not installed: ${f}")
  endif()
endforeach()
if(EXISTS ${WORK}/prefix/include/sphstream/formats/formats/hdf5_util.h)
  message(FATAL_ERROR "formats/hdf5_util.h is internal to formats (it needs hdf5.h)")
endif()

# Only the installed package: the source tree's include paths are not handed to the examples.
run(${CMAKE_COMMAND} -S ${ROOT}/examples -B ${WORK}/examples -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_PREFIX_PATH=${WORK}/prefix)
run(${CMAKE_COMMAND} --build ${WORK}/examples -j2)

# Each target exposes its own headers only: a program linking sphstream::formats cannot include a
# header of sphstream::core, and builds once it links sphstream::core.
file(WRITE ${WORK}/exposure/main.cpp "#include \"runtime/core/camera.h\"\nint main() { return 0; }\n")
file(WRITE ${WORK}/exposure/CMakeLists.txt "cmake_minimum_required(VERSION 3.25)
project(exposure LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(sphstream REQUIRED)
add_executable(with_formats main.cpp)
target_link_libraries(with_formats PRIVATE sphstream::formats)
add_executable(with_core main.cpp)
target_link_libraries(with_core PRIVATE sphstream::core)
")
run(${CMAKE_COMMAND} -S ${WORK}/exposure -B ${WORK}/exposure/build -DCMAKE_PREFIX_PATH=${WORK}/prefix)
run(${CMAKE_COMMAND} --build ${WORK}/exposure/build --target with_core)
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK}/exposure/build --target with_formats
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
if(rc EQUAL 0)
  message(FATAL_ERROR "a program linking sphstream::formats included runtime/core/camera.h")
endif()

run(${WORK}/examples/column_image ${SNAPSHOT} ${WORK}/example.npy 128)
message(STATUS "column_image: ${out}")
string(REGEX MATCH "eye ([^ ]+) look_at ([^ ]+) size ([0-9]+)" _ "${out}")
if(NOT CMAKE_MATCH_3)
  message(FATAL_ERROR "column_image printed no camera: ${out}")
endif()
run(${WORK}/prefix/bin/sphstream render ${SNAPSHOT} --eye ${CMAKE_MATCH_1} --look-at ${CMAKE_MATCH_2}
    --fov 40 --width ${CMAKE_MATCH_3} --height ${CMAKE_MATCH_3} --raw ${WORK}/program.npy)
run(${WORK}/prefix/bin/sphstream compare ${WORK}/example.npy ${WORK}/program.npy --json)
message(STATUS "example vs program: ${out}")
string(REGEX MATCH "\"rel_l2\": *([0-9.eE+-]+)" _ "${out}")
# The same pipeline, settings and backend on the same particles: the images are bit for bit
# equal; 1e-6 allows only for a thread schedule's order of additions.
if(CMAKE_MATCH_1 STREQUAL "" OR CMAKE_MATCH_1 GREATER 1e-6)
  message(FATAL_ERROR "the example's image differs from the program's: ${out}")
endif()
# Not two blank images: the snapshot's particles are all in view, so the image holds their mass.
string(REGEX MATCH "\"sum_a\": *([0-9.eE+-]+)" _ "${out}")
if(CMAKE_MATCH_1 STREQUAL "" OR NOT CMAKE_MATCH_1 GREATER 0)
  message(FATAL_ERROR "the example's image is empty: ${out}")
endif()
