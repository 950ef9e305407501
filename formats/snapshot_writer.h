// SnapshotWriter: streams ParticleBatches into GADGET snapshot files, batch by batch, so a
// generator of any size never holds the whole particle set (the counterpart of SnapshotReader).
//
// The total particle count and the set of columns are fixed when the writer opens: every file's
// header and block sizes are written up front and each append() fills its slice in place. Files
// are written through AtomicFile and renamed into place together by close(); a writer destroyed
// without close() (an exception, a failed write) leaves none of its files behind.
//
// Conventions written (the SPH conventions of DESIGN.md):
// - SmoothingLength / HSML is GADGET's support radius H = 2h (ParticleBatch::h is h).
// - Coordinates are float64 in HDF5 always (the stiff scene sits at 1e9; float32 would destroy
//   it). The other floating-point columns are float32 unless double_precision is set. GADGET-1
//   stores every float block in one precision: double_precision selects float64 for all of them.
// - Gas only (PartType0 / npart[0]), MassTable all zero so masses are explicit per particle.
// - ParticleIDs are 1-based in stream order: particle i of the stream gets ID i + 1.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "formats/particle_batch.h"

namespace sphstream::formats {

enum class SnapshotFormat { GadgetHdf5, Gadget1 };

inline const char* snapshot_format_name(SnapshotFormat f) {
  return f == SnapshotFormat::GadgetHdf5 ? "gadget-hdf5" : "gadget1";
}

inline bool has_hdf5_extension(const std::string& path) {
  auto ends = [&](const std::string& e) {
    return path.size() >= e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0;
  };
  return ends(".hdf5") || ends(".h5");
}

// From the extension: .hdf5 / .h5 -> GadgetHdf5, anything else -> Gadget1.
inline SnapshotFormat snapshot_format_from_path(const std::string& path) {
  return has_hdf5_extension(path) ? SnapshotFormat::GadgetHdf5 : SnapshotFormat::Gadget1;
}

struct SnapshotWriteOptions {
  SnapshotFormat format = SnapshotFormat::GadgetHdf5;
  std::uint64_t total_count = 0;  // particles that append() will deliver over all files
  int files = 1;                  // NumFilesPerSnapshot; particles split as evenly as possible
  bool double_precision = false;  // float64 for the non-coordinate float columns (see above)
  bool has_density = true;        // batches carry density (GADGET-1 requires it)
  // Extra columns from ParticleBatch::fields, HDF5 only: scalar names ("InternalEnergy") and base
  // names of vector fields ("Name" for Name.x/.y/.z, written as (N,3)). "Velocities" always
  // exists in the file (zeros unless listed). Names of the standard datasets (Coordinates,
  // ParticleIDs, Masses, Density, SmoothingLength) are skipped. GADGET-1 uses only
  // "InternalEnergy" (its U block) and "Velocities" from the list; unlisted, they are zeros.
  std::vector<std::string> fields;
  double box_size = 0.0, time = 0.0, redshift = 0.0;
};

class SnapshotWriter {
 public:
  virtual ~SnapshotWriter() = default;
  // The next batch.size() particles of the stream. Throws std::invalid_argument when the batch
  // lacks a promised column or overruns total_count.
  virtual void append(const ParticleBatch& batch) = 0;
  // Checks that exactly total_count particles arrived, flushes and renames every file into place.
  virtual void close() = 0;
  // The output files, in order (one, or path with the file number inserted).
  virtual const std::vector<std::string>& paths() const = 0;
};

// The file names of a K-file snapshot: K == 1 -> {path}; otherwise "snap.hdf5" -> snap.0.hdf5 …
// snap.K-1.hdf5 (number before a .hdf5/.h5 extension) and "snap" -> snap.0 … snap.K-1.
inline std::vector<std::string> snapshot_file_paths(const std::string& path, int files) {
  if (files < 1) throw std::invalid_argument(path + ": the number of files must be >= 1");
  if (files == 1) return {path};
  const std::size_t dot = path.rfind('.');
  const bool ext = has_hdf5_extension(path);
  std::vector<std::string> out;
  for (int i = 0; i < files; ++i) {
    out.push_back(ext ? path.substr(0, dot) + "." + std::to_string(i) + path.substr(dot)
                      : path + "." + std::to_string(i));
  }
  return out;
}

// Particles in file i of a K-file snapshot of n particles: the first n % K files get one more.
inline std::uint64_t snapshot_file_count(std::uint64_t n, int files, int i) {
  const auto k = static_cast<std::uint64_t>(files);
  return n / k + (static_cast<std::uint64_t>(i) < n % k ? 1 : 0);
}

// The column names write_snapshot() passes as SnapshotWriteOptions::fields for this batch:
// every scalar field, and the base name of every complete vector field (x, y and z present).
inline std::vector<std::string> writable_fields(const ParticleBatch& batch) {
  std::vector<std::string> out;
  for (const auto& [name, column] : batch.fields) {
    const bool component = name.size() > 2 && name[name.size() - 2] == '.' &&
                           (name.back() == 'x' || name.back() == 'y' || name.back() == 'z');
    if (!component) {
      out.push_back(name);
    } else if (name.back() == 'x') {
      const std::string base = name.substr(0, name.size() - 2);
      if (batch.fields.count(base + ".y") && batch.fields.count(base + ".z")) out.push_back(base);
    }
  }
  return out;
}

// Throws std::invalid_argument unless every column the writer promised is in `batch` with
// batch.size() entries: x, y, z, h, mass, density when has_density, and each of `fields`
// (vector fields by component). Velocities are optional (zeros when absent).
inline void check_batch_columns(const ParticleBatch& batch, const std::string& path,
                                bool has_density, const std::vector<std::string>& fields) {
  const std::size_t n = batch.size();
  auto check = [&](const std::vector<double>* c, const std::string& name) {
    if (c == nullptr || c->size() != n)
      throw std::invalid_argument(path + ": batch column " + name + " is missing or has " +
                                  (c ? std::to_string(c->size()) : std::string("no")) +
                                  " entries for " + std::to_string(n) + " particles");
  };
  check(&batch.y, "y");
  check(&batch.z, "z");
  check(&batch.h, "h");
  check(&batch.mass, "mass");
  if (has_density) check(&batch.density, "density");
  auto field = [&](const std::string& name) {
    auto it = batch.fields.find(name);
    check(it == batch.fields.end() ? nullptr : &it->second, name);
  };
  for (const auto& f : fields) {
    if (batch.fields.count(f)) {
      field(f);
    } else {
      for (const char* c : {".x", ".y", ".z"}) field(f + c);
    }
  }
}

std::unique_ptr<SnapshotWriter> open_gadget_hdf5_writer(const std::string& path,
                                                        const SnapshotWriteOptions& options);
std::unique_ptr<SnapshotWriter> open_gadget1_writer(const std::string& path,
                                                    const SnapshotWriteOptions& options);

inline std::unique_ptr<SnapshotWriter> open_snapshot_writer(const std::string& path,
                                                            const SnapshotWriteOptions& options) {
  return options.format == SnapshotFormat::GadgetHdf5 ? open_gadget_hdf5_writer(path, options)
                                                      : open_gadget1_writer(path, options);
}

// Convenience: one in-memory batch to a snapshot; total_count, has_density and fields are taken
// from the batch (the rest from `options`). Returns the files written.
inline std::vector<std::string> write_snapshot(const std::string& path, const ParticleBatch& batch,
                                               SnapshotWriteOptions options) {
  options.total_count = batch.size();
  options.has_density = batch.has_density();
  options.fields = writable_fields(batch);
  auto writer = open_snapshot_writer(path, options);
  writer->append(batch);
  writer->close();
  return writer->paths();
}

}  // namespace sphstream::formats
