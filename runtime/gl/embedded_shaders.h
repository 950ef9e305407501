// Shader sources compiled into the library at build time (runtime/gl/embed_shaders.cmake reads
// shaders/ and resolves `#include "common/x.glsl"`), so the program needs no shader files at run
// time. Names are paths relative to shaders/, e.g. "raymarch_slab.comp".
#pragma once

#include <string_view>

namespace sphstream::runtime::gl {

// The fully included source, or nullptr for an unknown name.
const char* embedded_shader(std::string_view name);

}  // namespace sphstream::runtime::gl
