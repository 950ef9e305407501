// kNN smoothing lengths and SPH summation densities over a KdTree, in parallel over the tree
// order (consecutive queries are spatial neighbours).
#include "generate/sph_density.h"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/enumerable_thread_specific.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/partitioner.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "formats/input_error.h"
#include "generate/kd_tree.h"

namespace sphstream::gen {

void compute_knn_h_and_density(formats::ParticleBatch& b, int k, runtime::KernelType kernel) {
  const std::size_t n = b.size();
  if (k < 2 || static_cast<std::size_t>(k) > n)
    throw std::invalid_argument("compute_knn_h_and_density: need 2 <= k (" + std::to_string(k) +
                                ") <= particles (" + std::to_string(n) + ")");
  if (b.y.size() != n || b.z.size() != n || b.mass.size() != n)
    throw std::invalid_argument("compute_knn_h_and_density: x, y, z, mass differ in length");
  // Relative to the bounding-box centre: for a scene at 1e9 the differences are exact
  // (Sterbenz), and the tree works in coordinates of the scene's own size.
  Vec3 lo{b.x[0], b.y[0], b.z[0]}, hi = lo;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 p{b.x[i], b.y[i], b.z[i]};
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
  }
  const Vec3 c{0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])};
  std::vector<Vec3> rel(n);
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
    rel[i] = {b.x[i] - c[0], b.y[i] - c[1], b.z[i] - c[2]};
  });
  const KdTree tree(rel);
  b.h.assign(n, 0.0);
  b.density.assign(n, 0.0);
  const auto& order = tree.tree_order();
  tbb::enumerable_thread_specific<std::vector<Neighbour>> scratch;
  std::atomic<std::size_t> first_bad{std::numeric_limits<std::size_t>::max()};
  // simple_partitioner: the ranges (and so each query's bound, and the order in which its
  // neighbours are found and summed) depend only on n, never on the thread count or scheduling,
  // so the densities are bitwise reproducible.
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, n, 1024),
      [&](const auto& r) {
        auto& heap = scratch.local();
        // The previous query p of this range bounds the next: d_k(q) <= d_k(p) + |q - p|, since
        // p's k nearest all lie within that distance of q. The slack covers rounding in the bound.
        double prev_support = std::numeric_limits<double>::infinity();
        Vec3 prev{0, 0, 0};
        for (std::size_t t = r.begin(); t != r.end(); ++t) {
          const std::uint32_t i = order[t];
          const Vec3& q = rel[i];
          const double step =
              std::sqrt((q[0] - prev[0]) * (q[0] - prev[0]) + (q[1] - prev[1]) * (q[1] - prev[1]) +
                        (q[2] - prev[2]) * (q[2] - prev[2]));
          const double bound = (prev_support + step) * (1.0 + 1e-12);
          tree.knn(q, k, heap, bound * bound);
          if (heap.size() < static_cast<std::size_t>(k)) tree.knn(q, k, heap);  // never expected
          const double support = std::sqrt(heap.front().d2);  // 2h: distance to the k-th nearest
          prev_support = support;
          prev = q;
          const double h = 0.5 * support;
          if (!(h > 0.0)) {
            std::size_t cur = first_bad.load();
            while (i < cur && !first_bad.compare_exchange_weak(cur, i)) {
            }
            continue;
          }
          double rho = 0.0;
          for (const Neighbour& nb : heap)
            rho += b.mass[nb.index] * runtime::kernel_W(kernel, std::sqrt(nb.d2), h);
          b.h[i] = h;
          b.density[i] = rho;
        }
      },
      tbb::simple_partitioner());
  if (first_bad.load() != std::numeric_limits<std::size_t>::max())
    throw formats::InputError("generated particles", "Coordinates",
                              static_cast<std::int64_t>(first_bad.load()),
                              std::to_string(k - 1) + " coincident neighbours, h would be 0");
}

double poisson_knn_density_bias(int k, runtime::KernelType kernel) {
  if (k < 3) throw std::invalid_argument("poisson_knn_density_bias: needs k >= 3");
  const double self_over_mean = runtime::kernel_w(kernel, 0.0) * 32.0 * std::numbers::pi / 3.0;
  return 1.0 + self_over_mean / (k - 2);
}

}  // namespace sphstream::gen
