// Minimal RAII wrappers for GL buffers, textures and framebuffers (DSA, GL 4.5), and a tally of
// the bytes they hold so the renderer can report its peak GPU memory (RenderStats::gpu_bytes).
#pragma once

#include <epoxy/gl.h>

#include <cstddef>
#include <cstdint>
#include <utility>

namespace sphstream::runtime::gl {

// Current and peak bytes of the buffers/textures created through these wrappers.
struct GpuMemoryTally {
  std::uint64_t current = 0, peak = 0;
  void add(std::uint64_t n) {
    current += n;
    if (current > peak) peak = current;
  }
  void remove(std::uint64_t n) { current -= n; }
};

template <void (*Delete)(GLsizei, const GLuint*)>
class GlHandle {
 public:
  GlHandle() = default;
  ~GlHandle() { reset(); }
  GlHandle(GlHandle&& o) noexcept { *this = std::move(o); }
  GlHandle& operator=(GlHandle&& o) noexcept {
    if (this != &o) {
      reset();
      std::swap(id_, o.id_);
      std::swap(bytes_, o.bytes_);
      std::swap(tally_, o.tally_);
    }
    return *this;
  }
  GlHandle(const GlHandle&) = delete;
  GlHandle& operator=(const GlHandle&) = delete;

  GLuint id() const { return id_; }
  std::uint64_t bytes() const { return bytes_; }
  explicit operator bool() const { return id_ != 0; }
  void reset() {
    if (id_) Delete(1, &id_);
    if (tally_) tally_->remove(bytes_);
    id_ = 0;
    bytes_ = 0;
    tally_ = nullptr;
  }
  // Takes ownership of `id`, which holds `bytes` of GPU memory.
  void adopt(GLuint id, std::uint64_t bytes, GpuMemoryTally* tally) {
    reset();
    id_ = id;
    bytes_ = bytes;
    tally_ = tally;
    if (tally_) tally_->add(bytes_);
  }

 private:
  GLuint id_ = 0;
  std::uint64_t bytes_ = 0;
  GpuMemoryTally* tally_ = nullptr;
};

inline void delete_buffers(GLsizei n, const GLuint* ids) { glDeleteBuffers(n, ids); }
inline void delete_textures(GLsizei n, const GLuint* ids) { glDeleteTextures(n, ids); }
inline void delete_framebuffers(GLsizei n, const GLuint* ids) { glDeleteFramebuffers(n, ids); }

using Buffer = GlHandle<delete_buffers>;
using Texture = GlHandle<delete_textures>;
using Framebuffer = GlHandle<delete_framebuffers>;

// Immutable-storage buffer of `bytes` (dynamic, so glNamedBufferSubData can refill it).
inline Buffer make_buffer(std::size_t bytes, GpuMemoryTally* tally, const void* data = nullptr) {
  GLuint id = 0;
  glCreateBuffers(1, &id);
  glNamedBufferStorage(id, GLsizeiptr(bytes ? bytes : 4), data,
                       GL_DYNAMIC_STORAGE_BIT | GL_MAP_READ_BIT);
  Buffer b;
  b.adopt(id, bytes, tally);
  return b;
}

}  // namespace sphstream::runtime::gl
