// Snapshot reading throughput (particles/s, MB/s) for each input format, 1e6 gas particles by
// default: the files are written once by the project's writers, then read whole per iteration.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

#include "formats/raw_format.h"
#include "formats/snapshot_reader.h"
#include "formats/snapshot_writer.h"
#include "generate/plummer.h"

namespace sphstream::bench {
namespace {

namespace fs = std::filesystem;

// Format 0: GADGET HDF5, 1: GADGET format 1 (float32), 2: GADGET format 1 (float64), 3: raw.
std::string bench_file(int format, std::uint64_t n) {
  const fs::path dir = fs::temp_directory_path() / "sphstream-bench";
  fs::create_directories(dir);
  const char* ext[] = {".hdf5", ".f4.gadget", ".f8.gadget", ".raw"};
  const std::string path = (dir / ("plummer-" + std::to_string(n) + ext[format])).string();
  if (fs::exists(path)) return path;
  gen::PlummerOptions o;
  o.n = n;
  o.compute_sph = false;  // positions and masses suffice for reading; h and rho set below
  formats::ParticleBatch b = gen::make_plummer(o);
  b.h.assign(n, 0.05);
  b.density.assign(n, 1.0);
  if (format == 3) {
    formats::write_raw(path, b);
  } else {
    formats::SnapshotWriteOptions w;
    w.format = format == 0 ? formats::SnapshotFormat::GadgetHdf5 : formats::SnapshotFormat::Gadget1;
    w.double_precision = format == 2;
    formats::write_snapshot(path, b, w);
  }
  return path;
}

void BM_ReadSnapshot(benchmark::State& state) {
  const std::string path = bench_file(int(state.range(0)), std::uint64_t(state.range(1)));
  const double bytes = double(fs::file_size(path));
  std::size_t n = 0;
  for (auto _ : state) n = formats::read_snapshot({path}).size();
  state.counters["particles_per_s"] =
      benchmark::Counter(double(n), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["MB_per_s"] =
      benchmark::Counter(bytes / 1e6, benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(path);
}
BENCHMARK(BM_ReadSnapshot)->ArgsProduct({{0, 1, 2, 3}, {1000000}})->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace sphstream::bench
