// SnapshotReader: one interface over every input format, streaming by particle range so that
// preprocess can read inputs many times larger than memory.
//
// open_snapshot() sniffs the format of the first file (HDF5 signature, GADGET binary record
// markers in either endianness, the sphstream raw magic) and takes all given files as the parts of
// one multi-file snapshot (NumFilesPerSnapshot / NumPart_Total), in the order given.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "formats/particle_batch.h"
#include "formats/particle_columns.h"

namespace sphstream::formats {

struct ReadOptions {
  int particle_type = 0;  // GADGET PartType; 0 = gas
  // Extra named fields to read besides positions, h, mass and density (read when present,
  // unless `density` is false). Empty: none. "*": every per-particle scalar or (N,3) dataset of the
  // type.
  std::vector<std::string> fields;
  // The density, when the input has it. False: not read (the column density of the density
  // field needs only positions, h and masses; a 4·10⁶-particle render reads 16 MB less).
  bool density = true;
};

struct SnapshotInfo {
  std::vector<std::string> files;
  std::string format;           // "gadget-hdf5", "swift-hdf5", "gadget1", "gadget2", "raw"
  std::string hsml_convention;  // e.g. "GADGET SmoothingLength is the support radius H; h = H/2"
  std::uint64_t count = 0;      // particles of the selected type over all files
  double box_size = 0.0;        // 0 if not periodic / unknown
  double time = 0.0;
  double redshift = 0.0;
  std::vector<std::string> available_fields;  // names read() can return in ParticleBatch::fields
};

class SnapshotReader {
 public:
  virtual ~SnapshotReader() = default;
  virtual const SnapshotInfo& info() const = 0;
  // Particles [first, first + n) of the selected type across all files, validated: throws
  // InputError naming file, field and first bad index for NaN/Inf positions, h <= 0, m <= 0,
  // rho <= 0 or a non-finite value.
  virtual ParticleBatch read(std::uint64_t first, std::uint64_t n) = 0;
  // Positions, h and masses of every particle read where they lie in the files (mapped into
  // memory), validated as read() validates them: where the format and the file allow it (HDF5
  // datasets stored contiguous, unfiltered, as native float32 or float64), else nullopt and the
  // caller reads. One ParticleColumns per part file; `mapping` keeps them valid.
  struct Mapped {
    std::vector<ParticleColumns> parts;
    std::shared_ptr<const void> mapping;
  };
  virtual std::optional<Mapped> map() { return std::nullopt; }
};

std::unique_ptr<SnapshotReader> open_snapshot(const std::vector<std::string>& paths,
                                              const ReadOptions& options = {});

// All of an open reader's particles; an InputError naming `file` when the header's count does
// not fit in memory.
ParticleBatch read_all(SnapshotReader& reader, const std::string& file);
// Convenience: the whole snapshot in memory.
ParticleBatch read_snapshot(const std::vector<std::string>& paths, const ReadOptions& options = {},
                            SnapshotInfo* info = nullptr);

}  // namespace sphstream::formats
