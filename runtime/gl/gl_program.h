// Program: an RAII GL shader program built from embedded shader sources (embedded_shaders.h).
// Compile and link failures throw std::runtime_error naming the shader file(s) and carrying the
// driver's info log. `defines` are inserted right after the #version line of every stage, so one
// source can be specialised (e.g. "#define NORMALIZE 1").
#pragma once

#include <epoxy/gl.h>

#include <map>
#include <string>
#include <vector>

namespace sphstream::runtime::gl {

class Program {
 public:
  Program() = default;
  // `stages`: shader names relative to shaders/, the stage taken from the extension
  // (.comp, .vert, .geom, .frag).
  Program(const std::vector<std::string>& stages, const std::string& defines = "");
  ~Program();
  Program(Program&& o) noexcept : id_(o.id_) { o.id_ = 0; }
  Program& operator=(Program&& o) noexcept;
  Program(const Program&) = delete;
  Program& operator=(const Program&) = delete;

  GLuint id() const { return id_; }
  void use() const { glUseProgram(id_); }
  GLint uniform(const char* name) const { return glGetUniformLocation(id_, name); }

 private:
  GLuint id_ = 0;
};

// Programs built on first use and kept, keyed by stage names and defines.
class ProgramCache {
 public:
  const Program& get(const std::vector<std::string>& stages, const std::string& defines = "") {
    std::string key = defines;
    for (const auto& s : stages) key += "|" + s;
    auto it = programs_.find(key);
    if (it == programs_.end()) it = programs_.emplace(key, Program(stages, defines)).first;
    return it->second;
  }

 private:
  std::map<std::string, Program> programs_;
};

}  // namespace sphstream::runtime::gl
