// Render throughput and error against run time: each GL configuration's wall time beside its
// relative L2 error against the exact CPU reference at the same discretisation.
//   sphstream_bench --benchmark_format=json            (all)
//   sphstream_bench --benchmark_filter=Column          (column density only)
// Counters: particles/s, particle_pixel_pairs or particles_resampled, slabs processed/skipped,
// gpu_bytes, rel_l2 (vs ReferenceRenderer). Timing on llvmpipe uses glFinish + a CPU clock.
#include <benchmark/benchmark.h>

#include <string>

#include "bench/bench_scene.h"
#include "runtime/reference/reference_renderer.h"

namespace sphstream::bench {
namespace {

void set_counters(benchmark::State& state, const runtime::RenderStats& stats, double rel_l2) {
  state.counters["particles_per_s"] =
      benchmark::Counter(double(stats.particles_in_view), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["pairs"] = double(stats.particle_pixel_pairs);
  state.counters["resampled"] = double(stats.particles_resampled);
  state.counters["slabs"] = stats.slabs_total;
  state.counters["slabs_skipped"] = stats.slabs_skipped;
  state.counters["gpu_MiB"] = double(stats.gpu_bytes) / (1 << 20);
  state.counters["rel_l2"] = rel_l2;
}

// Args: particles, width, splat_max_radius_px (0 = exact splatting).
void BM_ColumnGl(benchmark::State& state) {
  const Scene& scene = plummer_scene(state.range(0), int(state.range(1)));
  runtime::RenderSettings s = settings_for(runtime::RenderMode::Column, scene);
  const std::string key = "column-" + std::to_string(state.range(0)) + "-" + std::to_string(state.range(1));
  const runtime::Image& ref = reference_image(key, scene, s);
  s.splat_max_radius_px = double(state.range(2));
  auto& gl = gl_renderer();
  runtime::RenderResult r;
  for (auto _ : state) r = gl.render({*scene.view, scene.particles, scene.depth, s});
  set_counters(state, r.stats, runtime::relative_l2(r.image, ref));
}
BENCHMARK(BM_ColumnGl)
    ->ArgsProduct({{100000}, {512}, {0, 8, 16, 32}})
    ->Args({1000000, 1024, 0})->Args({1000000, 1024, 8})->Args({1000000, 1024, 16})
    ->Args({1000000, 1024, 32})
    ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);

void BM_ColumnReference(benchmark::State& state) {
  const Scene& scene = plummer_scene(state.range(0), int(state.range(1)));
  const runtime::RenderSettings s = settings_for(runtime::RenderMode::Column, scene);
  runtime::ReferenceRenderer ref;
  runtime::RenderResult r;
  for (auto _ : state) r = ref.render({*scene.view, scene.particles, scene.depth, s});
  set_counters(state, r.stats, 0.0);
}
BENCHMARK(BM_ColumnReference)->Args({100000, 512})->Args({1000000, 1024})
    ->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

// Args: mode (1 dvr, 2 iso, 3 mixed), particles, width, slab slices.
void BM_SlabsGl(benchmark::State& state) {
  const auto mode = runtime::RenderMode(state.range(0));
  const Scene& scene = plummer_scene(state.range(1), int(state.range(2)));
  runtime::RenderSettings s = settings_for(mode, scene);
  s.slab_slices = int(state.range(3));
  const std::string key = std::string(runtime::mode_name(mode)) + "-" +
                          std::to_string(state.range(1)) + "-" + std::to_string(state.range(2));
  const runtime::Image& ref = reference_image(key, scene, s);
  auto& gl = gl_renderer();
  runtime::RenderResult r;
  for (auto _ : state) r = gl.render({*scene.view, scene.particles, scene.depth, s});
  for (const auto& [stage, sec] : r.stats.stage_seconds) state.counters["s_" + stage] = sec;
  set_counters(state, r.stats, runtime::relative_l2(r.image, ref));
}
// The reference at 1e6 particles and 512² takes far longer than the GL run it is checked
// against on this 2-core machine, so the error figures are taken at 1e5 and 256²; the 1e6 512²
// timings come from `sphstream render --stats` (see the issue notes).
BENCHMARK(BM_SlabsGl)
    ->ArgsProduct({{1, 2, 3}, {100000}, {256}, {32}})
    ->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

}  // namespace
}  // namespace sphstream::bench
