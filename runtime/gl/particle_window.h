// ParticleWindow: bounded GPU residency for per-particle arrays that are consumed in ranges.
//
// The host holds the full arrays (float, already camera-relative); the GPU holds a window of at
// most `capacity` particles of each, bound as SSBOs at fixed binding points. A range [a, b) with
// b − a <= capacity is made resident by re-uploading the window starting at a when needed, so
// GPU memory is bounded whatever the particle count, and ranges consumed in increasing order
// (slabs front to back, splat levels) upload each particle about once. capacity is also kept
// below the 128 MiB SSBO block guarantee for the widest array (vec4 of float).
#pragma once

#include <cstddef>
#include <vector>

#include "runtime/gl/gl_objects.h"

namespace sphstream::runtime::gl {

struct HostArray {
  GLuint binding;     // SSBO binding point
  int components;     // floats per particle (1, 2 or 4; std430 array stride)
  const float* data;  // size() * components floats
};

class ParticleWindow {
 public:
  // 65535 work groups of 64 invocations: one dispatch can cover a full window.
  static constexpr std::size_t kMaxCapacity = 65535 * 64;

  ParticleWindow(std::vector<HostArray> arrays, std::size_t count, GpuMemoryTally* tally,
                 std::size_t capacity = kMaxCapacity);

  std::size_t capacity() const { return capacity_; }
  // Makes [a, b) resident (b − a <= capacity), binds the SSBOs and returns the window index of a.
  std::size_t bind(std::size_t a, std::size_t b);
  double upload_seconds() const { return upload_seconds_; }
  std::size_t uploaded_particles() const { return uploaded_; }

 private:
  std::vector<HostArray> arrays_;
  std::vector<Buffer> buffers_;
  std::size_t count_, capacity_;
  std::size_t lo_ = 0, hi_ = 0;  // resident range
  double upload_seconds_ = 0.0;
  std::size_t uploaded_ = 0;
};

}  // namespace sphstream::runtime::gl
