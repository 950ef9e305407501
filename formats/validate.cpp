// Value checks and multi-file consistency checks shared by all snapshot readers (validate.h).
#include "formats/validate.h"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "formats/input_error.h"
#include "formats/particle_columns.h"

namespace sphstream::formats {

namespace {

// The first index in [0, n) for which bad(i) holds, or n; blocks on threads, the smallest
// index found wins, so the answer is the serial scan's.
template <typename Bad>
std::size_t first_where(std::size_t n, Bad bad) {
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, n, 65536), n,
      [&](const tbb::blocked_range<std::size_t>& r, std::size_t found) {
        for (std::size_t i = r.begin(); i < std::min(r.end(), found); ++i)
          if (bad(i)) return i;
        return found;
      },
      [](std::size_t a, std::size_t b) { return std::min(a, b); });
}

// Lambdas, not functions: first_where's loop then inlines them.
constexpr auto finite = [](double v) { return std::isfinite(v); };
constexpr auto finite_positive = [](double v) { return std::isfinite(v) && v > 0.0; };

[[noreturn]] void fail(const std::string& file, const std::string& label, std::uint64_t index,
                       const std::string& what, double value) {
  throw InputError(file, label, static_cast<std::int64_t>(index),
                   fmt::format("{} (value {})", what, value));
}

// Throws at the first of the count values v(i) that is not finite (or, `positive`, not > 0).
template <typename Column>
void check_column(const Column& v, std::size_t count, const std::string& file,
                  std::uint64_t first_index, const std::string& label, bool positive) {
  const std::size_t i =
      positive ? first_where(count, [&](std::size_t k) { return !finite_positive(v(k)); })
               : first_where(count, [&](std::size_t k) { return !finite(v(k)); });
  if (i == count) return;
  fail(file, label, first_index + i, std::isfinite(v(i)) ? "not > 0" : "not finite", v(i));
}

// The same for the positions x(i), y(i), z(i), naming the axis.
template <typename Column>
void check_positions(const Column& x, const Column& y, const Column& z, std::size_t count,
                     const std::string& file, std::uint64_t first_index,
                     const ColumnLabels& labels) {
  const std::size_t i = first_where(count, [&](std::size_t k) {
    return !(std::isfinite(x(k)) && std::isfinite(y(k)) && std::isfinite(z(k)));
  });
  if (i == count) return;
  const double bad = !std::isfinite(x(i)) ? x(i) : !std::isfinite(y(i)) ? y(i) : z(i);
  const int axis = !std::isfinite(x(i)) ? 0 : !std::isfinite(y(i)) ? 1 : 2;
  const std::string& label = labels.axes[axis].empty() ? labels.position : labels.axes[axis];
  fail(file, label, first_index + i, fmt::format("position {} not finite", "xyz"[axis]), bad);
}

// Element k of v[begin, ...).
auto from(const std::vector<double>& v, std::size_t begin) {
  return [p = v.data() + begin](std::size_t k) { return p[k]; };
}

std::string file_name_of(const std::string& path) {
  return std::filesystem::path(path).filename().string();
}

}  // namespace

void validate_particles(const ParticleBatch& batch, std::size_t begin, std::size_t count,
                        const std::string& file, std::uint64_t first_index,
                        const ColumnLabels& labels) {
  if (count == 0) return;
  check_positions(from(batch.x, begin), from(batch.y, begin), from(batch.z, begin), count, file,
                  first_index, labels);
  check_column(from(batch.h, begin), count, file, first_index, labels.h, true);
  check_column(from(batch.mass, begin), count, file, first_index, labels.mass, true);
  if (batch.has_density())
    check_column(from(batch.density, begin), count, file, first_index, labels.density, true);
  for (const auto& [name, column] : batch.fields) {
    const auto it = labels.fields.find(name);
    check_column(from(column, begin), count, file, first_index,
                 it == labels.fields.end() ? name : it->second, false);
  }
}

void validate_columns(const ParticleColumns& c, const std::string& file,
                      const ColumnLabels& labels) {
  auto of = [](const ColumnView& v) { return [&v](std::size_t k) { return v[k]; }; };
  check_positions(of(c.x), of(c.y), of(c.z), c.count, file, 0, labels);
  check_column(of(c.h), c.count, file, 0, labels.h, true);
  check_column(of(c.mass), c.count, file, 0, labels.mass, true);
}

void check_box_size(const std::string& file, const std::string& label, double box_size) {
  if (std::isfinite(box_size) && box_size >= 0.0) return;
  throw InputError(file, label, -1,
                   fmt::format("is {}; a periodic box side must be finite and >= 0", box_size));
}

std::vector<PartSpan> split_range(const std::vector<std::uint64_t>& part_counts,
                                  std::uint64_t first, std::uint64_t n) {
  std::uint64_t total = 0;
  for (const std::uint64_t c : part_counts) total += c;
  if (first > total || n > total - first)
    throw std::out_of_range(
        fmt::format("read({}, {}): the snapshot has {} particles", first, n, total));
  std::vector<PartSpan> spans;
  std::uint64_t part_begin = 0;
  std::size_t out = 0;
  for (std::size_t p = 0; p < part_counts.size() && n > 0; ++p) {
    const std::uint64_t part_end = part_begin + part_counts[p];
    if (first < part_end) {
      const std::uint64_t take = std::min(n, part_end - first);
      spans.push_back({p, first - part_begin, take, out});
      out += take;
      first += take;
      n -= take;
    }
    part_begin = part_end;
  }
  return spans;
}

std::vector<std::string> snapshot_part_paths(const std::vector<std::string>& paths,
                                             std::uint64_t num_files,
                                             const std::string& num_files_label) {
  if (num_files == 0) num_files = 1;
  if (paths.size() == num_files) return paths;
  if (paths.size() != 1)
    throw InputError(
        paths.front(), num_files_label, -1,
        fmt::format("the snapshot has {} files but {} were given", num_files, paths.size()));
  // Only part 0 given: its siblings differ in the part index, "snap.0.hdf5" -> "snap.1.hdf5"
  // or "snap_005.0" -> "snap_005.1".
  const std::filesystem::path p0(paths.front());
  const std::string name = p0.filename().string();
  std::string prefix, suffix;
  if (const auto pos = name.rfind(".0."); pos != std::string::npos) {
    prefix = name.substr(0, pos + 1);
    suffix = name.substr(pos + 2);
  } else if (name.size() > 2 && name.compare(name.size() - 2, 2, ".0") == 0) {
    prefix = name.substr(0, name.size() - 1);
  } else {
    throw InputError(paths.front(), num_files_label, -1,
                     fmt::format("the snapshot has {} files but only this one was given, and its "
                                 "name has no '.0.' part index to find the others by",
                                 num_files));
  }
  std::vector<std::string> parts{paths.front()};
  for (std::uint64_t i = 1; i < num_files; ++i) {
    const std::string sibling = (p0.parent_path() / (prefix + std::to_string(i) + suffix)).string();
    if (!std::filesystem::exists(sibling))
      throw InputError(paths.front(), num_files_label, -1,
                       fmt::format("the snapshot has {} files but part {} is missing: {}",
                                   num_files, i, sibling));
    parts.push_back(sibling);
  }
  return parts;
}

void check_total_count(const std::vector<std::string>& files,
                       const std::vector<std::uint64_t>& counts_this_file, std::uint64_t total,
                       const std::string& total_label, const std::string& this_file_label) {
  std::uint64_t sum = 0;
  for (const std::uint64_t c : counts_this_file) sum += c;
  if (sum == total) return;
  std::string per_file;
  for (std::size_t i = 0; i < files.size(); ++i)
    per_file += fmt::format("{}{}={}", i ? ", " : "", file_name_of(files[i]), counts_this_file[i]);
  throw InputError(files.front(), total_label, -1,
                   fmt::format("is {} but {} over the {} file(s) adds up to {} ({})", total,
                               this_file_label, files.size(), sum, per_file));
}

}  // namespace sphstream::formats
