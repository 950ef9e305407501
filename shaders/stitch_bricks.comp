#version 450
// Continuity of the data-adaptive grid across brick seams (runtime/reference/reference_adaptive.cpp
// does the same in double; brick_grid.h says why it suffices):
// PASS 1, near face: every vertex of level u_level's lattice on the slab's first slice takes the
//         previous slab's far face F (sums over the padded grid, [j][i]).
// PASS 2, lateral seams of level u_level (run from the coarsest level down): a lattice vertex on
//         a tile boundary line that belongs to a level-u_level brick and is also contained in a
//         coarser non-empty brick takes the coarsest such brick's interpolant. Invocations cover
//         the boundary lines only: u_axis 0 the columns i = 16·t, 1 the rows j = 16·t.
// PASS 3, far face: F(i, j) = the interpolant of the brick containing (i, j) on the slab's last
//         slice (0 in an empty brick), for the next slab.
layout(local_size_x = 64) in;

layout(std430, binding = 2) buffer Numerator { float num[]; };
layout(std430, binding = 3) buffer Denominator { float den[]; };
layout(std430, binding = 10) buffer FaceNum { float face_num[]; };
layout(std430, binding = 11) buffer FaceDen { float face_den[]; };

#include "common/bricks.glsl"

uniform int u_level;
uniform int u_axis;

int padded_columns() { return kTile * u_tiles.x + 1; }
int padded_rows() { return kTile * u_tiles.y + 1; }

void main() {
#if PASS == 1
  const ivec3 d = lattice_dims(u_level);
  const int v = int(gl_GlobalInvocationID.x);
  if (v >= d.x * d.y) return;
  const int I = v % d.x, J = v / d.x, st = 1 << u_level;
  const int f = (J * st) * padded_columns() + I * st;
  const int idx = lattice_index(u_level, ivec3(I, J, 0));
  num[idx] = face_num[f];
#if DENOMINATOR
  den[idx] = face_den[f];
#endif
#elif PASS == 2
  const ivec3 d = lattice_dims(u_level);
  const int st = 1 << u_level, per_tile = kTile / st;
  // Invocation → (line, position along it, slice).
  const int lines = u_axis == 0 ? u_tiles.x + 1 : u_tiles.y + 1;
  const int along = u_axis == 0 ? d.y : d.x;
  const int v = int(gl_GlobalInvocationID.x);
  if (v >= lines * along * d.z) return;
  const int line = v % lines, a = (v / lines) % along, K = v / (lines * along);
  const int I = u_axis == 0 ? line * per_tile : a, J = u_axis == 0 ? a : line * per_tile;
  const int i = I * st, j = J * st;
  // Bricks containing column (i, j): tiles i/16 and, on a boundary, i/16 − 1 (likewise j).
  int own = 0, coarse = -1;
  for (int c = 0; c < 4; ++c) {
    const int tx = i / kTile - (c & 1), ty = j / kTile - (c >> 1);
    if (tx < 0 || ty < 0 || tx >= u_tiles.x || ty >= u_tiles.y) continue;
    if (i > kTile * (tx + 1) || j > kTile * (ty + 1)) continue;
    const int l = level_of_tile(tx, ty);
    if (l == u_level) own = 1;
    coarse = max(coarse, l);
  }
  if (own == 0 || coarse <= u_level) return;
  const vec2 s = lattice_sums(coarse, float(i), float(j), float(K << depth_level(u_level)));
  const int idx = lattice_index(u_level, ivec3(I, J, K));
  num[idx] = s.x;
#if DENOMINATOR
  den[idx] = s.y;
#endif
#else
  const int v = int(gl_GlobalInvocationID.x);
  const int pc = padded_columns();
  if (v >= pc * padded_rows()) return;
  const int i = v % pc, j = v / pc;
  const int level = level_of_tile(tile_of_index(float(i), u_tiles.x), tile_of_index(float(j), u_tiles.y));
  vec2 s = vec2(0.0);
  if (level >= 0) s = lattice_sums(level, float(i), float(j), float(u_slab_slices));
  face_num[v] = s.x;
  face_den[v] = s.y;
#endif
}
