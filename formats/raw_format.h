// The sphstream raw particle format (formats/RAW_FORMAT.md): little-endian, magic "SPHSRAW\0",
// version, particle count, a table of named, typed columns (x y z h mass [density] [more]), then
// the columns one after another. Simple enough to write from numpy in ten lines, for users whose
// data comes from neither GADGET nor SWIFT. `h` is stored in the sphstream convention (support 2h).
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "formats/particle_batch.h"
#include "formats/snapshot_reader.h"

namespace sphstream::formats {

inline constexpr char kRawMagic[8] = {'S', 'P', 'H', 'S', 'R', 'A', 'W', '\0'};
inline constexpr std::size_t kRawNameBytes = 24;  // column names: up to 24 ASCII bytes

// Whether the first bytes of a file are the raw format's magic.
bool is_raw_magic(const unsigned char* bytes, std::size_t n);

// The raw snapshot made of `paths` (one or more files read as one, in order). Throws InputError
// naming the file and column on a bad header, a missing required column, a truncated file.
std::unique_ptr<SnapshotReader> open_raw_snapshot(const std::vector<std::string>& paths,
                                                  const ReadOptions& options);

// Writes `batch` to `path` as float64 columns x y z h mass [density] then every field in name
// order, through an AtomicFile (nothing is left at `path` on failure). Throws
// std::invalid_argument for columns of unequal length or a field name longer than 24 bytes.
void write_raw(const std::string& path, const ParticleBatch& batch);

}  // namespace sphstream::formats
