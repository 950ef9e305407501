# Install rules and the CMake package: `find_package(sphstream)` gives the libraries as
# namespaced targets with their public headers, under the dependencies they were built with.
#   sphstream::formats     snapshot readers and writers, the LOD store format
#   sphstream::preprocess  snapshots to LOD stores (depends on formats)
#   sphstream::core        camera, perspective grid, kernels, images (depends on formats)
#   sphstream::reference, sphstream::cpu, sphstream::gl   the three renderers (each on core)
#   sphstream::pager       store nodes paged for a frame sequence (on core)
#   sphstream::stream      the frame pipeline: sources, frames, the backend choice (on all above)
#   sphstream::runtime     everything a program that renders needs (stream and what it uses)
#   sphstream::generate    the synthetic scenes of `sphstream generate`
# Each library exposes only its own public headers: they install under include/sphstream/<name>/
# in the tree's layout (include/sphstream/stream/runtime/stream/frame_pipeline.h), and that
# folder is the target's include directory, so a program includes
# "runtime/stream/frame_pipeline.h" as the sources do, and sees a library's headers only when it
# links the library (directly or through one that does).
include(CMakePackageConfigHelpers)

set(SPHSTREAM_PACKAGE_LIBRARIES
    formats=sphstream_formats preprocess=sphstream_preprocess generate=sphstream_generate
    runtime/core=sphstream_core runtime/reference=sphstream_reference runtime/cpu=sphstream_cpu
    runtime/gl=sphstream_gl runtime/pager=sphstream_pager runtime/stream=sphstream_stream)

add_library(sphstream_runtime INTERFACE)
target_link_libraries(sphstream_runtime INTERFACE sphstream_stream)

set(exported sphstream_runtime)
foreach(entry IN LISTS SPHSTREAM_PACKAGE_LIBRARIES)
  string(REPLACE "=" ";" pair "${entry}")
  list(GET pair 0 dir)
  list(GET pair 1 target)
  string(REPLACE "sphstream_" "" short "${target}")
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${short})
  add_library(sphstream::${short} ALIAS ${target})
  # formats/hdf5_util.h is the HDF5 readers' own (it includes hdf5.h, a private dependency).
  install(DIRECTORY ${SPHSTREAM_ROOT}/${dir}/
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/sphstream/${short}/${dir}
          FILES_MATCHING PATTERN "*.h" PATTERN "hdf5_util.h" EXCLUDE)
  target_include_directories(${target}
                             INTERFACE $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/sphstream/${short}>)
  list(APPEND exported ${target})
endforeach()
set_target_properties(sphstream_runtime PROPERTIES EXPORT_NAME runtime)
add_library(sphstream::runtime ALIAS sphstream_runtime)

install(TARGETS ${exported} EXPORT sphstreamTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS sphstream RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT sphstreamTargets NAMESPACE sphstream::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sphstream)
configure_package_config_file(${SPHSTREAM_ROOT}/cmake/sphstreamConfig.cmake.in
                              ${CMAKE_BINARY_DIR}/sphstreamConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sphstream)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/sphstreamConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/sphstreamConfig.cmake
              ${CMAKE_BINARY_DIR}/sphstreamConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sphstream)

# The layering the targets describe, as the check of tests/layering_check.cmake reads it: each
# module folder and the folders of the libraries it links, directly or through others.
set(layering "")
foreach(entry IN LISTS SPHSTREAM_PACKAGE_LIBRARIES)
  string(REPLACE "=" ";" pair "${entry}")
  list(GET pair 0 dir)
  list(GET pair 1 target)
  set(seen "")
  set(queue ${target})
  while(queue)
    list(POP_FRONT queue t)
    get_target_property(links ${t} LINK_LIBRARIES)
    get_target_property(ilinks ${t} INTERFACE_LINK_LIBRARIES)
    foreach(l IN LISTS links ilinks)
      if(l MATCHES "^sphstream_" AND NOT l IN_LIST seen)
        list(APPEND seen ${l})
        list(APPEND queue ${l})
      endif()
    endforeach()
  endwhile()
  set(allowed ${dir})
  foreach(other IN LISTS SPHSTREAM_PACKAGE_LIBRARIES)
    string(REPLACE "=" ";" p2 "${other}")
    list(GET p2 0 d2)
    list(GET p2 1 t2)
    if(t2 IN_LIST seen)
      list(APPEND allowed ${d2})
    endif()
  endforeach()
  string(REPLACE ";" "," allowed "${allowed}")
  string(APPEND layering "${dir}:${allowed}\n")
endforeach()
file(WRITE ${CMAKE_BINARY_DIR}/layering.txt "${layering}")
