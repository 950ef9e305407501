// The stiff two-cluster scene: two Plummer samples, concatenated, offset, then kNN h and density.
#include "generate/stiff_scene.h"

#include <cmath>
#include <stdexcept>

#include "generate/plummer.h"
#include "generate/sph_density.h"

namespace sphstream::gen {

StiffScene make_stiff(const StiffOptions& o) {
  if (o.n < 2) throw std::invalid_argument("stiff: n must be >= 2");
  if (!(o.scale_ratio > 0.0) || !(o.mass_ratio > 0.0) || !std::isfinite(o.offset))
    throw std::invalid_argument("stiff: ratios must be positive and the offset finite");
  StiffScene s;
  s.wide_count = o.n / 2;
  s.wide_scale = o.scale;
  s.wide_mass = o.mass;
  s.dense_scale = o.scale * o.scale_ratio;
  s.dense_mass = o.mass * o.mass_ratio;
  for (int a = 0; a < 3; ++a) s.wide_center[a] = o.offset + o.center[a];
  s.dense_center = s.wide_center;
  s.dense_center[0] += 2.0 * o.scale;

  PlummerOptions wide;
  wide.n = s.wide_count;
  wide.seed = o.seed;
  wide.scale = s.wide_scale;
  wide.mass = s.wide_mass;
  wide.center = s.wide_center;
  wide.compute_sph = false;
  wide.stream = 1;
  PlummerOptions dense = wide;
  dense.n = o.n - s.wide_count;
  dense.scale = s.dense_scale;
  dense.mass = s.dense_mass;
  dense.center = s.dense_center;
  dense.stream = 2;

  s.batch = make_plummer(wide);
  const formats::ParticleBatch d = make_plummer(dense);
  auto cat = [](std::vector<double>& to, const std::vector<double>& from) {
    to.insert(to.end(), from.begin(), from.end());
  };
  cat(s.batch.x, d.x);
  cat(s.batch.y, d.y);
  cat(s.batch.z, d.z);
  cat(s.batch.mass, d.mass);
  cat(s.batch.fields.at("InternalEnergy"), d.fields.at("InternalEnergy"));
  compute_knn_h_and_density(s.batch, o.neighbours, o.kernel);
  return s;
}

}  // namespace sphstream::gen
