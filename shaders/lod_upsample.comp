#version 450
// 3D level of detail (slab_renderer.h): adds the trilinear interpolant of a lattice of step 2s
// (source) to the lattice of step s (target) of the same slab, both vertex-aligned: target vertex
// (I, J, K) lies at source index (I/2, J/2, K/2), so every other target vertex coincides with a
// source vertex and the others take the mean of 2, 4 or 8 neighbours. Applied from the coarsest
// level down to the slab itself (s = 1), this sums every level's trilinear interpolant into the
// slab: a piecewise multilinear function is reproduced exactly by interpolating it again on a
// finer vertex-aligned lattice, so the cascade equals direct interpolation from each level.
// One invocation per target vertex (non-atomic: it owns its vertex). Layout [K][J][I], I fastest.
layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, binding = 2) buffer TargetNum { float tnum[]; };
layout(std430, binding = 3) buffer TargetDen { float tden[]; };
layout(std430, binding = 7) readonly buffer SourceNum { float snum[]; };
layout(std430, binding = 8) readonly buffer SourceDen { float sden[]; };

uniform ivec3 u_target;  // target lattice columns, rows, slices
uniform ivec3 u_source;  // source lattice columns, rows, slices (covers the target: 2(n−1) >= m−1)
uniform int u_target_base, u_source_base;  // index of each lattice's vertex 0 in its buffer

void main() {
  const ivec3 t = ivec3(gl_GlobalInvocationID.xy, gl_WorkGroupID.z);
  if (t.x >= u_target.x || t.y >= u_target.y) return;
  const ivec3 a = t >> 1;
  const ivec3 odd = t & 1;  // 1: halfway between source vertices a and a + 1
  const ivec3 b = min(a + odd, u_source - 1);
  float n = 0.0;
#if DENOMINATOR
  float d = 0.0;
#endif
  const float w = 1.0 / float((1 + odd.x) * (1 + odd.y) * (1 + odd.z));
  for (int c = 0; c < 8; ++c) {
    const ivec3 pick = ivec3(c & 1, (c >> 1) & 1, c >> 2);
    if (any(greaterThan(pick, odd))) continue;
    const ivec3 v = mix(a, b, bvec3(pick));
    const int idx = u_source_base + (v.z * u_source.y + v.y) * u_source.x + v.x;
    n += snum[idx];
#if DENOMINATOR
    d += sden[idx];
#endif
  }
  const int ti = u_target_base + (t.z * u_target.y + t.y) * u_target.x + t.x;
  tnum[ti] += w * n;
#if DENOMINATOR
  tden[ti] += w * d;
#endif
}
