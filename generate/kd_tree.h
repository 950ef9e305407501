// KdTree: exact k-nearest-neighbour queries over a static point set, for the generators' SPH
// smoothing lengths. Balanced (median split along the widest axis of each node's tight bounding
// box), implicit heap layout (children of node i are 2i+1 and 2i+2, every leaf at the same
// depth), points stored in tree order so a leaf is contiguous. Built in parallel with TBB;
// queries are const and thread-safe. Scale-free: Plummer cores and the 10^4 scale ratios of the
// stiff scene cost the same as uniform data (a uniform grid would not).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

namespace sphstream::gen {

using Vec3 = std::array<double, 3>;

struct Neighbour {
  double d2;            // squared distance to the query
  std::uint32_t index;  // index into the points given to the constructor
};

class KdTree {
 public:
  // Points in any coordinates; for accuracy pass them relative to a point near their centre.
  // At most 2^32 - 1 points.
  explicit KdTree(const std::vector<Vec3>& points, int leaf_size = 12);

  std::size_t size() const { return points_.size(); }

  // The k nearest points to q (a point of the set is its own nearest, at distance 0), as a
  // max-heap on d2 in `out` (out.front() is the k-th nearest); k <= size(). Ties at the k-th
  // distance are broken arbitrarily; the k-th distance itself is exact.
  // `bound2`, if given, must be >= the squared k-th neighbour distance (e.g. from a nearby
  // query: d_k(q) <= d_k(p) + |q - p|); it prunes the search before the heap is full.
  void knn(const Vec3& q, int k, std::vector<Neighbour>& out,
           double bound2 = std::numeric_limits<double>::infinity()) const;

  // Tree order: tree_order()[t] is the input index of the t-th point in leaf order. Visiting
  // queries in this order keeps consecutive queries spatially close (cache-friendly).
  const std::vector<std::uint32_t>& tree_order() const { return index_; }

 private:
  struct Box {
    Vec3 lo, hi;
  };
  void build(std::size_t node, std::size_t lo, std::size_t hi, int depth);
  struct Query;
  void search(std::size_t node, std::size_t lo, std::size_t hi, int depth, Query& query) const;

  std::vector<Vec3> points_;          // tree order
  std::vector<std::uint32_t> index_;  // tree order -> input index
  std::vector<Box> boxes_;            // per node, tight
  int depth_ = 0;                     // leaves are at this depth
};

}  // namespace sphstream::gen
