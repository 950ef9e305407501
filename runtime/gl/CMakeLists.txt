# sphstream_gl: the OpenGL 4.5 renderer over headless EGL. Shaders under shaders/ are embedded at
# build time into a generated .cpp (embed_shaders.cmake), so the library needs no files at run time.
file(GLOB SPHSTREAM_GL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
file(GLOB_RECURSE SPHSTREAM_SHADER_FILES CONFIGURE_DEPENDS
     ${SPHSTREAM_ROOT}/shaders/*.comp ${SPHSTREAM_ROOT}/shaders/*.vert
     ${SPHSTREAM_ROOT}/shaders/*.geom ${SPHSTREAM_ROOT}/shaders/*.frag
     ${SPHSTREAM_ROOT}/shaders/*.glsl)
set(SPHSTREAM_EMBEDDED_SHADERS ${CMAKE_CURRENT_BINARY_DIR}/embedded_shaders.cpp)
add_custom_command(
  OUTPUT ${SPHSTREAM_EMBEDDED_SHADERS}
  COMMAND ${CMAKE_COMMAND} -DSHADER_DIR=${SPHSTREAM_ROOT}/shaders
          -DOUTPUT=${SPHSTREAM_EMBEDDED_SHADERS} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  DEPENDS ${SPHSTREAM_SHADER_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  COMMENT "Embedding shaders/ into the GL library"
  VERBATIM)
add_library(sphstream_gl STATIC ${SPHSTREAM_GL_SOURCES} ${SPHSTREAM_EMBEDDED_SHADERS})
target_link_libraries(sphstream_gl PUBLIC sphstream_core PkgConfig::EPOXY TBB::tbb)
