// ParticleWindow: windowed SSBO uploads of per-particle arrays (see particle_window.h).
#include "runtime/gl/particle_window.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

namespace sphstream::runtime::gl {

ParticleWindow::ParticleWindow(std::vector<HostArray> arrays, std::size_t count,
                               GpuMemoryTally* tally, std::size_t capacity)
    : arrays_(std::move(arrays)),
      count_(count),
      capacity_(std::max<std::size_t>(1, std::min({capacity, count, kMaxCapacity}))) {
  for (const auto& a : arrays_)
    buffers_.push_back(make_buffer(capacity_ * a.components * sizeof(float), tally));
}

std::size_t ParticleWindow::bind(std::size_t a, std::size_t b) {
  if (b - a > capacity_) throw std::logic_error("ParticleWindow: range exceeds capacity");
  if (a < lo_ || b > hi_) {
    const auto t0 = std::chrono::steady_clock::now();
    lo_ = a;
    hi_ = std::min(count_, a + capacity_);
    for (std::size_t k = 0; k < arrays_.size(); ++k) {
      const std::size_t c = arrays_[k].components;
      glNamedBufferSubData(buffers_[k].id(), 0, GLsizeiptr((hi_ - lo_) * c * sizeof(float)),
                           arrays_[k].data + lo_ * c);
    }
    uploaded_ += hi_ - lo_;
    upload_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  for (std::size_t k = 0; k < arrays_.size(); ++k)
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, arrays_[k].binding, buffers_[k].id());
  return a - lo_;
}

}  // namespace sphstream::runtime::gl
