// KdTree construction (parallel median splits) and the branch-and-bound k-nearest search.
#include "generate/kd_tree.h"

#include <oneapi/tbb/parallel_invoke.h>

#include <algorithm>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace sphstream::gen {
namespace {

// Squared distance from q to the box (0 inside).
inline double box_distance2(const Vec3& q, const Vec3& lo, const Vec3& hi) {
  double d2 = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double d = q[a] < lo[a] ? lo[a] - q[a] : (q[a] > hi[a] ? q[a] - hi[a] : 0.0);
    d2 += d * d;
  }
  return d2;
}

inline bool heap_less(const Neighbour& a, const Neighbour& b) { return a.d2 < b.d2; }

constexpr std::size_t kParallelBuildSize = 1 << 15;

}  // namespace

KdTree::KdTree(const std::vector<Vec3>& points, int leaf_size) {
  if (points.size() >= std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument("KdTree: too many points");
  if (leaf_size < 1) throw std::invalid_argument("KdTree: leaf_size must be >= 1");
  const std::size_t n = points.size();
  // Depth so that the largest leaf (ceil(n / 2^depth)) holds at most leaf_size points.
  while ((n + (std::size_t{1} << depth_) - 1) >> depth_ > static_cast<std::size_t>(leaf_size))
    ++depth_;
  points_ = points;
  index_.resize(n);
  std::iota(index_.begin(), index_.end(), 0u);
  boxes_.resize((std::size_t{2} << depth_) - 1);
  if (n > 0) build(0, 0, n, 0);
}

void KdTree::build(std::size_t node, std::size_t lo, std::size_t hi, int depth) {
  Box& box = boxes_[node];
  box.lo = box.hi = lo < hi ? points_[lo] : Vec3{0, 0, 0};
  for (std::size_t i = lo; i < hi; ++i) {
    for (int a = 0; a < 3; ++a) {
      box.lo[a] = std::min(box.lo[a], points_[i][a]);
      box.hi[a] = std::max(box.hi[a], points_[i][a]);
    }
  }
  if (depth == depth_) return;
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (box.hi[a] - box.lo[a] > box.hi[axis] - box.lo[axis]) axis = a;
  const std::size_t mid = lo + (hi - lo) / 2;
  // Partition points and their input indices together via a permutation of [lo, hi).
  std::vector<std::uint32_t> perm(hi - lo);
  std::iota(perm.begin(), perm.end(), 0u);
  std::nth_element(perm.begin(), perm.begin() + (mid - lo), perm.end(),
                   [&](std::uint32_t a, std::uint32_t b) {
                     const double pa = points_[lo + a][axis], pb = points_[lo + b][axis];
                     return pa < pb || (pa == pb && a < b);
                   });
  std::vector<Vec3> p(hi - lo);
  std::vector<std::uint32_t> idx(hi - lo);
  for (std::size_t i = 0; i < perm.size(); ++i) {
    p[i] = points_[lo + perm[i]];
    idx[i] = index_[lo + perm[i]];
  }
  std::copy(p.begin(), p.end(), points_.begin() + lo);
  std::copy(idx.begin(), idx.end(), index_.begin() + lo);
  auto left = [&] { build(2 * node + 1, lo, mid, depth + 1); };
  auto right = [&] { build(2 * node + 2, mid, hi, depth + 1); };
  if (hi - lo >= kParallelBuildSize) {
    tbb::parallel_invoke(left, right);
  } else {
    left();
    right();
  }
}

// One search: the heap of the k best so far, and while it is not full the caller's bound
// (points and boxes beyond it cannot be among the k nearest; those at it may tie).
struct KdTree::Query {
  const Vec3& q;
  std::size_t k;
  double bound2;
  std::vector<Neighbour>& heap;
  bool full() const { return heap.size() == k; }
  // Whether something at squared distance d2 may still enter the k nearest.
  bool admits(double d2) const { return full() ? d2 < heap.front().d2 : d2 <= bound2; }
};

void KdTree::knn(const Vec3& q, int k, std::vector<Neighbour>& out, double bound2) const {
  if (k < 1 || static_cast<std::size_t>(k) > size())
    throw std::invalid_argument("KdTree::knn: k must be in [1, size()]");
  out.clear();
  out.reserve(static_cast<std::size_t>(k));
  Query query{q, static_cast<std::size_t>(k), bound2, out};
  search(0, 0, size(), 0, query);
}

void KdTree::search(std::size_t node, std::size_t lo, std::size_t hi, int depth,
                    Query& query) const {
  const Vec3& q = query.q;
  std::vector<Neighbour>& heap = query.heap;
  if (depth == depth_) {
    for (std::size_t i = lo; i < hi; ++i) {
      const double dx = q[0] - points_[i][0], dy = q[1] - points_[i][1], dz = q[2] - points_[i][2];
      const double d2 = dx * dx + dy * dy + dz * dz;
      if (!query.admits(d2)) continue;
      if (!query.full()) {
        heap.push_back({d2, index_[i]});
        std::push_heap(heap.begin(), heap.end(), heap_less);
      } else {
        std::pop_heap(heap.begin(), heap.end(), heap_less);
        heap.back() = {d2, index_[i]};
        std::push_heap(heap.begin(), heap.end(), heap_less);
      }
    }
    return;
  }
  const std::size_t mid = lo + (hi - lo) / 2;
  const std::size_t a = 2 * node + 1, b = 2 * node + 2;
  const double da = box_distance2(q, boxes_[a].lo, boxes_[a].hi);
  const double db = box_distance2(q, boxes_[b].lo, boxes_[b].hi);
  // A box no closer than the current k-th distance cannot improve the k smallest distances.
  if (da <= db) {
    if (query.admits(da)) search(a, lo, mid, depth + 1, query);
    if (query.admits(db)) search(b, mid, hi, depth + 1, query);
  } else {
    if (query.admits(db)) search(b, mid, hi, depth + 1, query);
    if (query.admits(da)) search(a, lo, mid, depth + 1, query);
  }
}

}  // namespace sphstream::gen
