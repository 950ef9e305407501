#include "runtime/core/periodic.h"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

namespace sphstream::runtime {

PeriodicBox locate_periodic_box(double L, const glm::dvec3& lo, const glm::dvec3& hi) {
  PeriodicBox box;
  if (!(L > 0.0)) return box;
  const double slack = 1e-6 * L;  // positions written as float32 may round onto the face
  auto inside = [&](double origin) {
    for (int a = 0; a < 3; ++a)
      if (lo[a] < origin - slack || hi[a] > origin + L + slack) return false;
    return true;
  };
  for (double origin : {0.0, -0.5 * L}) {
    if (inside(origin)) {
      box.lo = glm::dvec3(origin);
      box.size = L;
      return box;
    }
  }
  return box;
}

formats::ParticleBatch periodic_images(std::span<const formats::ParticleBatch* const> parts,
                                       const PeriodicBox& box) {
  formats::ParticleBatch out;
  if (!box.enabled()) return out;
  const double L = box.size;
  // The first part's columns decide which columns the images carry.
  const formats::ParticleBatch* first = nullptr;
  for (const auto* p : parts)
    if (p->size()) first = first ? first : p;
  if (!first) return out;
  for (const auto& [name, column] : first->fields) out.fields[name];
  const bool has_density = first->has_density();
  for (const formats::ParticleBatch* part : parts) {
    const formats::ParticleBatch& b = *part;
    for (std::size_t i = 0; i < b.size(); ++i) {
      const double r = 2.0 * b.h[i];
      if (r > 0.5 * L)
        throw std::invalid_argument("periodic box of side " + std::to_string(L) +
                                    ": a kernel support of radius " + std::to_string(r) +
                                    " exceeds L/2");
      const double p[3] = {b.x[i] - box.lo.x, b.y[i] - box.lo.y, b.z[i] - box.lo.z};
      // Per axis the shifts that bring the support back across a face it crosses.
      double shifts[3][2];
      int count[3];
      for (int a = 0; a < 3; ++a) {
        count[a] = 0;
        shifts[a][count[a]++] = 0.0;
        if (p[a] - r < 0.0)
          shifts[a][count[a]++] = L;
        else if (p[a] + r > L)
          shifts[a][count[a]++] = -L;
      }
      for (int sx = 0; sx < count[0]; ++sx)
        for (int sy = 0; sy < count[1]; ++sy)
          for (int sz = 0; sz < count[2]; ++sz) {
            if (sx == 0 && sy == 0 && sz == 0) continue;
            out.x.push_back(b.x[i] + shifts[0][sx]);
            out.y.push_back(b.y[i] + shifts[1][sy]);
            out.z.push_back(b.z[i] + shifts[2][sz]);
            out.h.push_back(b.h[i]);
            out.mass.push_back(b.mass[i]);
            if (has_density) out.density.push_back(b.density[i]);
            for (auto& [name, column] : out.fields) column.push_back(b.fields.at(name)[i]);
          }
    }
  }
  return out;
}

bool ClipBox::contains(const glm::dvec3& v) const {
  const glm::dvec3 c = local(v);
  return c.x >= 0.0 && c.x <= size && c.y >= 0.0 && c.y <= size && c.z >= 0.0 && c.z <= size;
}

void ClipBox::ray_interval(const glm::dvec3& dir, double& t0, double& t1) const {
  t0 = 0.0;
  t1 = std::numeric_limits<double>::infinity();
  const glm::dvec3 o = local(glm::dvec3(0.0));
  for (int a = 0; a < 3; ++a) {
    const double d = glm::dot(dir, axis[a]);
    if (d == 0.0) {
      if (o[a] < 0.0 || o[a] > size) t1 = -1.0;  // parallel to the slab, outside it
      continue;
    }
    double ta = (0.0 - o[a]) / d, tb = (size - o[a]) / d;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
}

bool ClipBox::crosses(const glm::dvec3& v, double radius) const {
  const glm::dvec3 c = local(v);
  for (int a = 0; a < 3; ++a)
    if (c[a] - radius < 0.0 || c[a] + radius > size) return true;
  return false;
}

bool ClipBox::outside(const glm::dvec3& v, double radius) const {
  const glm::dvec3 c = local(v);
  for (int a = 0; a < 3; ++a)
    if (c[a] + radius <= 0.0 || c[a] - radius >= size) return true;
  return false;
}

ClipBox clip_box(const PeriodicBox& box, const ViewTransform& view) {
  ClipBox c;
  if (!box.enabled()) return c;
  c.enabled = true;
  c.size = box.size;
  c.origin = view.to_view(box.lo);
  // The view-space image of world axis a: its components along the view axes.
  for (int a = 0; a < 3; ++a)
    c.axis[a] = glm::dvec3(view.right()[a], view.up()[a], view.forward()[a]);
  return c;
}

std::vector<glm::dvec3> visible_box_copies(const PeriodicBox& box, const ViewTransform& view,
                                           double far, double reach) {
  std::vector<glm::dvec3> out;
  if (!box.enabled()) return out;
  const double L = box.size;
  const double ty = view.tan_half_fov_y(), tx = ty * view.aspect();
  const glm::dvec3 eye = view.camera().eye;
  const glm::dvec3 cell = glm::floor((eye - box.lo) / L);  // the copy holding the eye
  const int n = int(std::ceil((far + reach) / L)) + 1;
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      for (int k = -n; k <= n; ++k) {
        const glm::dvec3 v = (cell + glm::dvec3(i, j, k)) * L;
        const glm::dvec3 lo = box.lo + v - reach, hi = box.lo + v + L + reach;
        // Beyond `far`: the nearest point of the grown cube is farther from the eye.
        const glm::dvec3 nearest = glm::clamp(eye, lo, hi);
        if (glm::length(nearest - eye) > far) continue;
        glm::dvec3 c[8];
        for (int q = 0; q < 8; ++q)
          c[q] =
              view.to_view({(q & 1) ? hi.x : lo.x, (q & 2) ? hi.y : lo.y, (q & 4) ? hi.z : lo.z});
        if (corners_outside_frustum(c, tx, ty)) continue;
        out.push_back(v);
      }
  return out;
}

}  // namespace sphstream::runtime
