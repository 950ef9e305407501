file(GLOB SPHSTREAM_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(sphstream ${SPHSTREAM_APP_SOURCES})
target_include_directories(sphstream PRIVATE ${CLI11_INCLUDE_DIR} ${SPHSTREAM_ROOT})
target_link_libraries(sphstream PRIVATE sphstream_stream sphstream_formats sphstream_core sphstream_reference
                                        sphstream_cpu sphstream_gl sphstream_pager sphstream_generate
                                        sphstream_preprocess)
# The program lands at build/sphstream, where scripts and benchmarks look for it.
set_target_properties(sphstream PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# `sphstream view` needs GLFW (libglfw3-dev); without it the command says how to get it.
find_package(glfw3 3.3 QUIET)
if(glfw3_FOUND)
  find_package(Threads REQUIRED)
  target_link_libraries(sphstream PRIVATE glfw PkgConfig::EPOXY Threads::Threads)
  target_compile_definitions(sphstream PRIVATE SPHSTREAM_HAVE_GLFW)
else()
  message(STATUS "GLFW not found: `sphstream view` is disabled (apt-get install libglfw3-dev)")
endif()
