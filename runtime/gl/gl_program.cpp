// Shader compilation and linking with readable error messages (see gl_program.h).
#include "runtime/gl/gl_program.h"

#include <stdexcept>

#include "runtime/gl/embedded_shaders.h"

namespace sphstream::runtime::gl {

namespace {

GLenum stage_of(const std::string& name) {
  auto ends = [&](const char* ext) {
    const std::string e(ext);
    return name.size() > e.size() && name.compare(name.size() - e.size(), e.size(), e) == 0;
  };
  if (ends(".comp")) return GL_COMPUTE_SHADER;
  if (ends(".vert")) return GL_VERTEX_SHADER;
  if (ends(".geom")) return GL_GEOMETRY_SHADER;
  if (ends(".frag")) return GL_FRAGMENT_SHADER;
  throw std::runtime_error("shader '" + name + "': unknown stage extension");
}

// Inserts `defines` after the first line (#version ...), keeping driver line numbers of the body
// shifted by a known amount (reported in the error message).
std::string specialise(const std::string& source, const std::string& defines) {
  const std::size_t eol = source.find('\n');
  if (eol == std::string::npos) return source + "\n" + defines;
  return source.substr(0, eol + 1) + defines + "\n" + source.substr(eol + 1);
}

GLuint compile(const std::string& name, const std::string& defines) {
  const char* src = embedded_shader(name);
  if (!src) throw std::runtime_error("shader '" + name + "' is not embedded in the library");
  const std::string text = specialise(src, defines);
  const GLuint s = glCreateShader(stage_of(name));
  const char* ptr = text.c_str();
  glShaderSource(s, 1, &ptr, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    GLint len = 0;
    glGetShaderiv(s, GL_INFO_LOG_LENGTH, &len);
    std::string log(std::size_t(len > 0 ? len : 1), '\0');
    glGetShaderInfoLog(s, len, nullptr, log.data());
    glDeleteShader(s);
    throw std::runtime_error("shaders/" + name + " (includes resolved, defines: '" + defines +
                             "'): compile failed:\n" + log);
  }
  return s;
}

}  // namespace

Program::Program(const std::vector<std::string>& stages, const std::string& defines) {
  std::vector<GLuint> shaders;
  std::string names;
  try {
    for (const auto& name : stages) {
      shaders.push_back(compile(name, defines));
      names += (names.empty() ? "" : ", ") + name;
    }
  } catch (...) {
    for (GLuint s : shaders) glDeleteShader(s);
    throw;
  }
  id_ = glCreateProgram();
  for (GLuint s : shaders) glAttachShader(id_, s);
  glLinkProgram(id_);
  for (GLuint s : shaders) glDeleteShader(s);
  GLint ok = 0;
  glGetProgramiv(id_, GL_LINK_STATUS, &ok);
  if (!ok) {
    GLint len = 0;
    glGetProgramiv(id_, GL_INFO_LOG_LENGTH, &len);
    std::string log(std::size_t(len > 0 ? len : 1), '\0');
    glGetProgramInfoLog(id_, len, nullptr, log.data());
    glDeleteProgram(id_);
    id_ = 0;
    throw std::runtime_error("program [" + names + "]: link failed:\n" + log);
  }
}

Program::~Program() {
  if (id_) glDeleteProgram(id_);
}

Program& Program::operator=(Program&& o) noexcept {
  if (this != &o) {
    if (id_) glDeleteProgram(id_);
    id_ = o.id_;
    o.id_ = 0;
  }
  return *this;
}

}  // namespace sphstream::runtime::gl
