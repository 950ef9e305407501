// ParticleColumns: particles read where they already lie, as typed strided columns, instead of
// the double arrays of a ParticleBatch (particle_batch.h): a NumPy array of float32 positions
// handed in by the Python module, or a batch's own columns. Positions, h and masses only, with
// the batch's conventions (h: support radius 2h; `scale` converts a stored convention).
//
// Why: a copy into double costs 40 bytes a particle of fresh memory and a pass over it; at 10⁸
// particles from a notebook that is 4 GB beside the user's 1.6 GB of float32 arrays. The column
// mode of the density field reads nothing else (runtime/core/world_particles.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "formats/particle_batch.h"
#include "formats/validate.h"

namespace sphstream::formats {

// Element i of a column of float32 or float64 values `stride` bytes apart, times `scale`; or a
// constant (no data).
class ColumnView {
 public:
  enum class Type : std::uint8_t { Float32, Float64, Constant };
  ColumnView() = default;
  static ColumnView of(const double* data, std::size_t stride_bytes = sizeof(double),
                       double scale = 1.0) {
    return ColumnView(data, stride_bytes, Type::Float64, scale);
  }
  static ColumnView of(const float* data, std::size_t stride_bytes = sizeof(float),
                       double scale = 1.0) {
    return ColumnView(data, stride_bytes, Type::Float32, scale);
  }
  static ColumnView constant(double value) {
    ColumnView c;
    c.scale_ = value;
    return c;
  }
  // One branch a value, the same for every element: predicted, and far cheaper than the
  // arithmetic its readers do per particle.
  double operator[](std::size_t i) const {
    switch (type_) {
      case Type::Float32:
        return scale_ * double(load<float>(data_ + i * stride_));
      case Type::Float64:
        return scale_ * load<double>(data_ + i * stride_);
      case Type::Constant:
        break;
    }
    return scale_;
  }
  // Elements [first, first + n) into out, as operator[] gives them, with one branch for all of
  // them: loops over blocks of particles read their columns so and vectorise the rest
  // (WorldParticles::load_block).
  void read(std::size_t first, std::size_t n, double* __restrict out) const {
    const unsigned char* p = data_ + first * stride_;
    switch (type_) {
      case Type::Float32:
        if (stride_ == sizeof(float)) {  // the common layout: a loop of plain loads
          for (std::size_t k = 0; k < n; ++k) out[k] = scale_ * double(load<float>(p + 4 * k));
        } else {
          for (std::size_t k = 0; k < n; ++k)
            out[k] = scale_ * double(load<float>(p + k * stride_));
        }
        return;
      case Type::Float64:
        if (stride_ == sizeof(double)) {
          for (std::size_t k = 0; k < n; ++k) out[k] = scale_ * load<double>(p + 8 * k);
        } else {
          for (std::size_t k = 0; k < n; ++k) out[k] = scale_ * load<double>(p + k * stride_);
        }
        return;
      case Type::Constant:
        break;
    }
    for (std::size_t k = 0; k < n; ++k) out[k] = scale_;
  }
  Type type() const { return type_; }
  // The values as a plain array when they are one (float64, contiguous, aligned, scale 1),
  // else nullptr: for readers that take that common case without a branch per value. (HDF5
  // places a dataset's raw data at any byte offset, NumPy arrays may be unaligned views.)
  const double* doubles() const {
    return type_ == Type::Float64 && stride_ == sizeof(double) && scale_ == 1.0 &&
                   reinterpret_cast<std::uintptr_t>(data_) % alignof(double) == 0
               ? reinterpret_cast<const double*>(data_)
               : nullptr;
  }

 private:
  template <class T>
  static T load(const unsigned char* p) {
    T v;
    std::memcpy(&v, p, sizeof v);  // strides need not keep alignment
    return v;
  }
  ColumnView(const void* data, std::size_t stride, Type type, double scale)
      : data_(static_cast<const unsigned char*>(data)),
        stride_(stride),
        type_(type),
        scale_(scale) {}
  const unsigned char* data_ = nullptr;
  std::size_t stride_ = 0;
  Type type_ = Type::Constant;
  double scale_ = 0.0;  // the constant's value for Type::Constant
};

struct ParticleColumns {
  std::size_t count = 0;
  ColumnView x, y, z;  // position, input length unit
  ColumnView h;        // smoothing length; support radius 2h
  ColumnView mass;
  // Density, where the batch has one (the volume modes' m/ρ and value range over resident
  // parts, runtime/gl/resident_slabs.h); a default ColumnView (a constant) when it has none.
  ColumnView density;
  std::size_t size() const { return count; }
  bool has_density() const { return density.type() != ColumnView::Type::Constant; }
};

// A batch's columns, borrowed: valid while the batch lives and is not resized.
ParticleColumns columns_of(const ParticleBatch& batch);
// The columns copied into a batch (positions, h, masses, and the density where there is one).
ParticleBatch to_batch(const ParticleColumns& columns);

// validate_particles (validate.h) for columns: finite positions, h > 0 and m > 0, all finite;
// InputError naming `file`, the column's label and the first bad index.
void validate_columns(const ParticleColumns& columns, const std::string& file,
                      const ColumnLabels& labels);

}  // namespace sphstream::formats
