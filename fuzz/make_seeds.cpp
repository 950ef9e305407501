// make_seeds DATA_DIR OUT_DIR: the seed corpora of the fuzz targets, from the real snapshots of
// tests/data. Each target gets the real files it reads and small copies (the first 300 particles,
// every field) in its own format, so that mutations also reach past the headers quickly:
// OUT_DIR/{hdf5,gadget,raw,store}/.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>

#include "formats/raw_format.h"
#include "formats/snapshot_reader.h"
#include "formats/snapshot_writer.h"
#include "preprocess/batch_source.h"
#include "preprocess/builder.h"

namespace fs = std::filesystem;
using namespace sphstream;

namespace {

formats::ParticleBatch first_particles(const std::string& path, std::size_t n) {
  formats::ReadOptions options;
  options.fields = {"*"};
  const auto reader = formats::open_snapshot({path}, options);
  return reader->read(0, std::min<std::uint64_t>(n, reader->info().count));
}

void write_seeds(const fs::path& snapshot, const fs::path& out) {
  const std::string stem = snapshot.stem().string();
  const formats::ParticleBatch b = first_particles(snapshot.string(), 300);
  formats::SnapshotWriteOptions hdf5;
  formats::write_snapshot((out / "hdf5" / (stem + "-300.hdf5")).string(), b, hdf5);
  formats::SnapshotWriteOptions gadget1;
  gadget1.format = formats::SnapshotFormat::Gadget1;
  // GADGET-1 carries the fixed blocks only; the fields stay in the other seeds.
  formats::ParticleBatch core = b;
  core.fields.clear();
  formats::write_snapshot((out / "gadget" / (stem + "-300.g1")).string(), core, gadget1);
  formats::write_raw((out / "raw" / (stem + "-300.raw")).string(), b);
  preprocess::BatchSource source(b, stem);
  preprocess::PreprocessConfig cfg;
  cfg.tree.leaf_capacity = 32;  // a few levels of tree in a few KB
  cfg.memory = 256ull << 20;
  preprocess::build_store(source, (out / "store" / (stem + "-300.store")).string(), cfg);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: make_seeds DATA_DIR OUT_DIR\n");
    return 2;
  }
  const fs::path data = argv[1], out = argv[2];
  for (const char* kind : {"hdf5", "gadget", "raw", "store"}) fs::create_directories(out / kind);
  try {
    for (const auto& entry : fs::directory_iterator(data)) {
      const fs::path& p = entry.path();
      if (p.extension() == ".hdf5")
        fs::copy_file(p, out / "hdf5" / p.filename(), fs::copy_options::overwrite_existing);
      if (p.extension() == ".gadget")
        fs::copy_file(p, out / "gadget" / p.filename(), fs::copy_options::overwrite_existing);
      if (p.extension() == ".hdf5" || p.extension() == ".gadget") write_seeds(p, out);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
