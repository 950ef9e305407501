// The range table of a frame's resident parts (resident_parts.h).
#include "runtime/gl/resident_parts.h"

#include <algorithm>
#include <cmath>

namespace sphstream::runtime::gl {

namespace {

// Particles [first, first + n) of arena block `block`, of a part whose origin is at `offset`.
struct Range {
  std::uint32_t block, first, n;
  const float* offset;
};

// Cuts the ranges into parts of at most cap particles, and writes every part's dispatches'
// table entries (their ranges by block) into `table`.
std::vector<RangePart> cut_parts(const std::vector<Range>& ranges, std::size_t cap,
                                 std::vector<RangeEntry>& table) {
  // A part's work groups, at least one a range, must fit one dispatch (a part's figures are
  // indexed by its groups, and a block's ranges of the part are one dispatch).
  constexpr std::size_t kMaxGroups = 65535;
  std::vector<std::vector<Range>> pieces(1);
  std::size_t room = cap, groups = 0;
  for (const Range& r : ranges)
    for (std::uint32_t i = 0; i < r.n;) {
      std::uint32_t n = std::uint32_t(std::min<std::size_t>(room, r.n - i));
      if (n == 0 || groups + (n + 63) / 64 > kMaxGroups) {
        pieces.emplace_back();
        room = cap;
        groups = 0;
        n = std::uint32_t(std::min<std::size_t>(room, r.n - i));
      }
      pieces.back().push_back({r.block, r.first + i, n, r.offset});
      i += n;
      room -= n;
      groups += (n + 63) / 64;
    }
  if (pieces.back().empty()) pieces.pop_back();
  std::vector<RangePart> parts;
  for (std::vector<Range>& piece : pieces) {
    std::stable_sort(piece.begin(), piece.end(),
                     [](const Range& a, const Range& b) { return a.block < b.block; });
    RangePart part;
    for (const Range& r : piece) {
      if (part.dispatches.empty() || part.dispatches.back().block != r.block)
        part.dispatches.push_back({r.block, table.size(), 0, 0});
      RangeDispatch& d = part.dispatches.back();
      table.push_back({r.first,
                       r.n,
                       std::uint32_t(d.groups),
                       0,
                       {r.offset[0], r.offset[1], r.offset[2], 0.0f}});
      ++d.ranges;
      d.groups += (r.n + 63) / 64;
    }
    for (const RangeDispatch& d : part.dispatches) part.groups += d.groups;
    parts.push_back(std::move(part));
  }
  return parts;
}

}  // namespace

ResidentParts make_resident_parts(GpuNodeCache& cache, const Frame& frame, std::size_t cap) {
  const WorldParticles& world = *frame.world;
  const ViewTransform& view = frame.view;
  const glm::dvec3 r = view.right(), u = view.up(), f = view.forward();
  const glm::dvec3 eye = view.camera().eye;
  // Each part's origin in view space, in double, then float: the GPU adds it to the part's
  // small relative positions.
  std::vector<std::array<float, 3>> offsets(world.parts());
  std::vector<Range> ranges;
  ResidentParts out;
  for (std::size_t k = 0; k < world.parts(); ++k) {
    if (world.part(k).size() == 0) continue;
    const GpuNode& node = cache.acquire(world.keys()[k], world.part(k));
    const glm::dvec3 d = (node.origin + world.shift(k)) - eye;
    offsets[k] = {float(glm::dot(d, r)), float(glm::dot(d, u)), float(glm::dot(d, f))};
    for (const GpuExtent& e : node.extents)
      ranges.push_back({e.block, e.first, e.n, offsets[k].data()});
    out.particles += node.count;
  }
  out.parts = cut_parts(ranges, std::max<std::size_t>(cap, 64), out.table);
  return out;
}

const Buffer& bind_range_table(RenderContext& rc, const ResidentParts& parts, GLuint binding) {
  const std::size_t bytes = sizeof(RangeEntry) * std::max<std::size_t>(parts.table.size(), 1);
  const Buffer& table = rc.scratch("resident_ranges", bytes);
  glNamedBufferSubData(table.id(), 0, GLsizeiptr(sizeof(RangeEntry) * parts.table.size()),
                       parts.table.data());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, binding, table.id());
  return table;
}

std::size_t dispatch_ranges(const Program& program, const RangePart& part, const GpuArena& arena) {
  program.use();
  std::size_t group_base = 0;
  for (const RangeDispatch& d : part.dispatches) {
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, arena.pos_h(d.block).id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, arena.mass_density(d.block).id());
    glUniform1ui(program.uniform("u_range_begin"), GLuint(d.range_begin));
    glUniform1ui(program.uniform("u_range_count"), GLuint(d.ranges));
    glUniform1ui(program.uniform("u_group_base"), GLuint(group_base));
    glDispatchCompute(GLuint(d.groups), 1, 1);
    group_base += d.groups;
  }
  return part.dispatches.size();
}

void set_view_uniforms(const Program& p, const ViewTransform& view) {
  const glm::dvec3 r = view.right(), u = view.up(), f = view.forward();
  // Column-major: column j holds the view axes' world component j.
  const float rot[9] = {float(r.x), float(u.x), float(f.x), float(r.y), float(u.y),
                        float(f.y), float(r.z), float(u.z), float(f.z)};
  const double tx = view.tan_half_fov_y() * view.aspect(), ty = view.tan_half_fov_y();
  glUniformMatrix3fv(p.uniform("u_rot"), 1, GL_FALSE, rot);
  glUniform4f(p.uniform("u_frustum"), float(tx), float(ty), float(1.0 / std::sqrt(1.0 + tx * tx)),
              float(1.0 / std::sqrt(1.0 + ty * ty)));
}

void record_cache_stats(const GpuNodeCache& cache, RenderStats& stats) {
  const GpuCacheStats& c = cache.stats();
  stats.extra["uploaded_bytes"] = c.uploaded_bytes;  // host to GPU this frame
  stats.extra["gpu_cache"] = {
      {"capacity_bytes", cache.capacity()}, {"resident_bytes", c.resident_bytes},
      {"resident_nodes", c.resident_nodes}, {"uploaded_bytes", c.uploaded_bytes},
      {"uploaded_nodes", c.uploaded_nodes}, {"hits", c.hits},
      {"evicted_nodes", c.evicted_nodes}};
}

}  // namespace sphstream::runtime::gl
