// ParticleBatch column management: resize, append and lookup by name. The conventions the columns
// carry (h with support 2h, positions in double) are set by the readers, see particle_batch.h.
#include "formats/particle_batch.h"

#include <tbb/parallel_for.h>

#include <stdexcept>

#include "formats/huge_pages.h"

namespace sphstream::formats {

void ParticleBatch::resize(std::size_t n) {
  std::vector<std::vector<double>*> columns = {&x, &y, &z, &h, &mass};
  // An empty density column means "the input has none"; keep that meaning.
  if (!density.empty()) columns.push_back(&density);
  for (auto& [name, column] : fields) columns.push_back(&column);
  // Zeroing (and faulting in) the new elements is most of the cost: columns on threads.
  tbb::parallel_for(std::size_t(0), columns.size(),
                    [&](std::size_t c) { resize_on_huge_pages(*columns[c], n); });
}

void ParticleBatch::append(const ParticleBatch& other) {
  if (size() == 0) {  // nothing here to keep: take other's columns as they are
    *this = other;
    return;
  }
  if (other.size() == 0) return;
  if (has_density() != other.has_density())
    throw std::invalid_argument(
        "ParticleBatch::append: one batch has a density column, the other not");
  if (fields.size() != other.fields.size())
    throw std::invalid_argument("ParticleBatch::append: the batches carry different fields");
  for (const auto& [name, column] : other.fields)
    if (!fields.count(name))
      throw std::invalid_argument("ParticleBatch::append: field '" + name + "' missing here");

  auto cat = [](std::vector<double>& dst, const std::vector<double>& src) {
    dst.insert(dst.end(), src.begin(), src.end());
  };
  cat(x, other.x);
  cat(y, other.y);
  cat(z, other.z);
  cat(h, other.h);
  cat(mass, other.mass);
  cat(density, other.density);
  for (const auto& [name, column] : other.fields) cat(fields[name], column);
}

const std::vector<double>* ParticleBatch::column(const std::string& name) const {
  if (name == "Density") return has_density() ? &density : nullptr;
  if (name == "SmoothingLength") return &h;
  if (name == "Masses") return &mass;
  const auto it = fields.find(name);
  return it == fields.end() ? nullptr : &it->second;
}

}  // namespace sphstream::formats
