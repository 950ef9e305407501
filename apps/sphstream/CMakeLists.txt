file(GLOB SPHSTREAM_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(sphstream ${SPHSTREAM_APP_SOURCES})
target_include_directories(sphstream PRIVATE ${CLI11_INCLUDE_DIR} ${SPHSTREAM_ROOT})
target_link_libraries(sphstream PRIVATE sphstream_stream sphstream_formats sphstream_core sphstream_reference
                                        sphstream_cpu sphstream_gl sphstream_pager sphstream_generate
                                        sphstream_preprocess)
# The program lands at build/sphstream, where scripts and benchmarks look for it.
set_target_properties(sphstream PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# `sphstream view` needs GLFW (libglfw3-dev) and, for its heads-up display, stb_easy_font
# (libstb-dev); without them the command says how to get them.
find_package(glfw3 3.3 QUIET)
find_path(SPHSTREAM_STB_INCLUDE stb/stb_easy_font.h)
if(glfw3_FOUND AND SPHSTREAM_STB_INCLUDE)
  find_package(Threads REQUIRED)
  target_link_libraries(sphstream PRIVATE glfw PkgConfig::EPOXY Threads::Threads)
  target_compile_definitions(sphstream PRIVATE SPHSTREAM_HAVE_GLFW)
else()
  message(STATUS "GLFW or stb not found: `sphstream view` is disabled "
                 "(apt-get install libglfw3-dev libstb-dev)")
endif()
