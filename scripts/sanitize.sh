#!/usr/bin/env bash
# The test suite built with ASan + UBSan (clang, build-asan/) and run: any memory error, leak
# outside the GL driver, or undefined behaviour fails its test. The same build holds the fuzz
# targets (scripts/fuzz.sh). Usage: scripts/sanitize.sh [--build-only]
set -euo pipefail
cd "$(dirname "$0")/.."
# -O1 and line tables only: ASan's reports keep file:line stacks, and building stays within CI's
# time (full debug info doubled the link time).
CC=clang-14 CXX=clang++-14 cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
  -DSPHSTREAM_BUILD_BENCH=OFF -DSPHSTREAM_BUILD_FUZZ=ON >/dev/null
cmake --build build-asan -j"$(nproc)"
[[ "${1:-}" == "--build-only" ]] && exit 0
source scripts/sanitizer_env.sh
# Left to the Release suite, to keep CI within its time: the GL-against-reference comparisons of
# the volume modes, 30 s to 3 min each here (the CPU reference's double-precision ray casting,
# instrumented); they ran clean under ASan + UBSan when the suite was measured whole (16 min).
# The cpu backend's comparisons with the same reference are left out likewise (1.5–3.5 min each);
# its own code still runs under the sanitizers in CpuVolume's other tests, CpuBackend.* and
# ExtremeVolume.SmoothingLengthsAndDepthsOverManyDecades. VolumeModes' signed-field coverage
# comparison (91 s here, the longest) went the same way: the reference's coverage runs
# instrumented in Coverage.* (tests/runtime); GL adds only a buffer and a shader define on the host.
slow='^(CameraInside\.EvenlySpacedZone|VolumeModes\.(Dvr|IsoAndMixed)Match(es)?Reference|'
slow+='VolumeModes\.(EarlyTermination|CoverageOfASignedField)|AdaptiveGrid\.|Lod\.(Dvr|IsoAndMixed|ResampledField)|'
slow+='GlPeriodic\.DvrMatches|CpuVolume\.(Dvr|IsoAndMixed)Match(es)?AdaptiveReference|'
slow+='ExtremeVolume\.CoordinatesOffsetByABillion|'
# The resident volume frames' comparisons with the host-prepared ones (40-70 s each here: three
# frames each, the host's preparation instrumented) and the fly-through's over both grids (2 min):
# the resident paths' host code runs instrumented in ResidentSlabs.SlabGroupsAsOneFrame (groups
# of slabs, the candidate arrays), ResidentVolumeStore.* (a store's flight on both grids: the
# cache, the passes' set-up, the brick grid from the GPU's minima), ResidentBricks.Entries* and
# ResidentSlabs.EmptyFrustum*.
slow+='ResidentSlabs\.(MatchesTheHost|UserDepth|WithoutDensities|PrecisionHolds|PeriodicBox|APart)|'
slow+='ResidentBricks\.(MatchesTheHost|PeriodicBox)|Fly\.GpuCacheKeepsNodesInTheVolumeModes)'
ctest --test-dir build-asan --output-on-failure -j2 --timeout 900 -E "$slow"
