// ParticleColumns of a batch (particle_columns.h); validate_columns is in validate.cpp.
#include "formats/particle_columns.h"

#include <tbb/parallel_for.h>

namespace sphstream::formats {

ParticleColumns columns_of(const ParticleBatch& b) {
  return {b.size(),
          ColumnView::of(b.x.data()),
          ColumnView::of(b.y.data()),
          ColumnView::of(b.z.data()),
          ColumnView::of(b.h.data()),
          ColumnView::of(b.mass.data()),
          b.has_density() ? ColumnView::of(b.density.data()) : ColumnView()};
}

ParticleBatch to_batch(const ParticleColumns& c) {
  ParticleBatch b;
  b.resize(c.size());
  if (c.has_density()) b.density.resize(c.size());
  tbb::parallel_for(std::size_t(0), c.size(), [&](std::size_t i) {
    b.x[i] = c.x[i], b.y[i] = c.y[i], b.z[i] = c.z[i], b.h[i] = c.h[i], b.mass[i] = c.mass[i];
    if (c.has_density()) b.density[i] = c.density[i];
  });
  return b;
}

}  // namespace sphstream::formats
