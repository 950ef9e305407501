#version 450
// 3D level of detail (slab_renderer.h): adds the trilinear interpolant of a lattice of step 2s
// (source) to the lattice of step s (target) of the same slab, both vertex-aligned: target vertex
// (I, J, K) lies at source index (I/2, J/2, K/2^u_depth_shift) (the adaptive grid's brick
// lattices are finer in depth than its isotropic LOD lattices, brick_grid.h, so their depth ratio
// is 1, 2 or 4), so some target vertices coincide with source vertices and the others take the
// linear blend of 2, 4 or 8 neighbours. Applied from the coarsest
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
uniform int u_depth_shift;                 // log2 of the depth step ratio (0, 1 or 2)

void main() {
  const ivec3 t = ivec3(gl_GlobalInvocationID.xy, gl_WorkGroupID.z);
  if (t.x >= u_target.x || t.y >= u_target.y) return;
  const ivec3 a = t >> ivec3(1, 1, u_depth_shift);
  // Fractions towards source vertex a + 1 (0: on vertex a).
  const vec3 frac = vec3(float(t.x & 1), float(t.y & 1), float(t.z & ((1 << u_depth_shift) - 1))) /
                    vec3(2.0, 2.0, float(1 << u_depth_shift));
  const ivec3 b = min(a + ivec3(greaterThan(frac, vec3(0.0))), u_source - 1);
  float n = 0.0;
#if DENOMINATOR
  float d = 0.0;
#endif
  for (int c = 0; c < 8; ++c) {
    const ivec3 pick = ivec3(c & 1, (c >> 1) & 1, c >> 2);
    const vec3 w3 = mix(1.0 - frac, frac, vec3(pick));
    const float w = w3.x * w3.y * w3.z;
    if (w == 0.0) continue;
    const ivec3 v = mix(a, b, bvec3(pick));
    const int idx = u_source_base + (v.z * u_source.y + v.y) * u_source.x + v.x;
    n += w * snum[idx];
#if DENOMINATOR
    d += w * sden[idx];
#endif
  }
  const int ti = u_target_base + (t.z * u_target.y + t.y) * u_target.x + t.x;
  tnum[ti] += n;
#if DENOMINATOR
  tden[ti] += d;
#endif
}
