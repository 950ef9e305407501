// Checks every reader applies: particle values (finite positions, h > 0, m > 0, rho > 0, finite
// extra fields) and the consistency of multi-file snapshots (part files present, particle counts
// adding up). Failures are InputErrors naming the file, the field as it is called in that file
// (e.g. "PartType0/SmoothingLength" or "HSML") and the first bad index, which is the index of the
// particle within that file among particles of the selected type.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "formats/particle_batch.h"

namespace sphstream::formats {

// How the batch's columns are called in the input file, for error messages.
struct ColumnLabels {
  std::string position;             // e.g. "PartType0/Coordinates", "POS"
  std::array<std::string, 3> axes;  // set when x, y, z are separate columns ("x", "y", "z")
  std::string h;                    // e.g. "PartType0/SmoothingLength", "HSML"
  std::string mass;                 // e.g. "PartType0/Masses", "Header/MassTable[0]", "MASS"
  std::string density;              // e.g. "PartType0/Density", "RHO"
  std::map<std::string, std::string> fields;  // batch field name -> label; missing: the name
};

// Validates particles [begin, begin + count) of `batch`, which are particles
// [first_index, first_index + count) of their type in `file`. Throws InputError at the first bad
// value of the first bad column (positions, h, mass, density, then fields by name).
void validate_particles(const ParticleBatch& batch, std::size_t begin, std::size_t count,
                        const std::string& file, std::uint64_t first_index,
                        const ColumnLabels& labels);

// Throws InputError naming `file` and `label` unless the header's periodic box side is finite
// and >= 0 (0: not periodic). An infinite or NaN side would be written into a store as null and
// wrap every position to NaN.
void check_box_size(const std::string& file, const std::string& label, double box_size);

// One piece of a read(first, n) that falls into one part file.
struct PartSpan {
  std::size_t part = 0;        // index into the part files
  std::uint64_t first = 0;     // first particle within that part
  std::uint64_t count = 0;     // particles to read from it
  std::size_t out_offset = 0;  // where they go in the output batch
};

// Splits the global range [first, first + n) over parts holding part_counts[i] particles each.
// Throws std::out_of_range if the range exceeds the total.
std::vector<PartSpan> split_range(const std::vector<std::uint64_t>& part_counts,
                                  std::uint64_t first, std::uint64_t n);

// The part files of a snapshot whose header says it has `num_files` parts. Given all parts, returns
// them unchanged; given only part 0, derives the others by replacing the ".0." part index in the
// file name (or a trailing ".0") and checks that they exist. Throws InputError otherwise, naming
// `num_files_label` (e.g. "Header/NumFilesPerSnapshot") and the missing file.
std::vector<std::string> snapshot_part_paths(const std::vector<std::string>& paths,
                                             std::uint64_t num_files,
                                             const std::string& num_files_label);

// Throws InputError (naming the first file and `total_label`) unless the per-file counts of a
// particle type add up to the header's total.
void check_total_count(const std::vector<std::string>& files,
                       const std::vector<std::uint64_t>& counts_this_file, std::uint64_t total,
                       const std::string& total_label, const std::string& this_file_label);

}  // namespace sphstream::formats
