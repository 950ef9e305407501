// The data-adaptive grid of one slab (runtime/core/brick_grid.h, brick_march.h): every level's
// lattice of the slab in one buffer pair num/den, level L from u_lattice_offset[L] on, laid out
// [K][J][I] (I fastest) with (16·tiles_x >> L) + 1 columns, (16·tiles_y >> L) + 1 rows and
// (slab_slices >> D) + 1 slices, D = depth_level(L); lattice vertex (I, J, K) of level L is grid
// vertex (I·2^L, J·2^L, k0 + K·2^D) (brick_grid.h: the depth lattice is finer). brick_level holds the slab's brick levels [ty][tx], −1 = empty.
// Needs `num` and `den` (float arrays) declared before it is included; den holds Σ w W (the
// Shepard denominator, which is the coverage) when DENOMINATOR, and field_of_sums divides by it
// when NORMALIZE.
const int kTile = 16;

layout(std430, binding = 9) readonly buffer BrickLevels { int brick_level[]; };

uniform ivec2 u_tiles;           // tiles_x, tiles_y
uniform int u_slab_slices;       // S
uniform int u_lattice_offset[5]; // per level
uniform int u_depth_finer;       // BrickGrid::depth_finer()

int depth_level(int level) { return max(level - u_depth_finer, 0); }

ivec3 lattice_dims(int level) {
  return ivec3((kTile * u_tiles.x >> level) + 1, (kTile * u_tiles.y >> level) + 1,
               (u_slab_slices >> depth_level(level)) + 1);
}

int lattice_index(int level, ivec3 v) {
  const ivec3 d = lattice_dims(level);
  return u_lattice_offset[level] + (v.z * d.y + v.y) * d.x + v.x;
}

int tile_of_index(float x, int tiles) { return clamp(int(floor(x / float(kTile))), 0, tiles - 1); }

int level_of_tile(int tx, int ty) { return brick_level[ty * u_tiles.x + tx]; }

// Trilinear interpolant of level `level`'s sums at full-resolution index (i, j) and slab-local
// slice k (0 … S): as lattice_coordinate() in brick_march.h, with the cell index clamped to the
// lattice (at a vertex the weights are 0 and 1, so the vertex value is returned whichever brick's
// cell is chosen).
vec2 lattice_sums(int level, float i, float j, float k) {
  const float st = float(1 << level);
  const ivec3 d = lattice_dims(level);
  const vec3 u = vec3(i / st, j / st, k / float(1 << depth_level(level)));
  const ivec3 c = clamp(ivec3(floor(u)), ivec3(0), d - 2);
  const vec3 t = clamp(u - vec3(c), 0.0, 1.0);
  vec2 s = vec2(0.0);
  for (int corner = 0; corner < 8; ++corner) {
    const ivec3 o = ivec3(corner & 1, (corner >> 1) & 1, corner >> 2);
    const vec3 w3 = mix(1.0 - t, t, vec3(o));
    const float w = w3.x * w3.y * w3.z;
    if (w == 0.0) continue;
    const int idx = lattice_index(level, c + o);
#if DENOMINATOR
    s += w * vec2(num[idx], den[idx]);
#else
    s.x += w * num[idx];
#endif
  }
  return s;
}

// The same at a lattice slice K of the level (k = K·2^L): bilinear, 4 reads.
vec2 lattice_bilinear(int level, float i, float j, int K) {
  const float st = float(1 << level);
  const ivec3 d = lattice_dims(level);
  const vec2 u = vec2(i, j) / st;
  const ivec2 c = clamp(ivec2(floor(u)), ivec2(0), d.xy - 2);
  const vec2 t = clamp(u - vec2(c), 0.0, 1.0);
  const int i00 = lattice_index(level, ivec3(c, K)), i01 = i00 + d.x;
#if DENOMINATOR
  const vec2 a = mix(vec2(num[i00], den[i00]), vec2(num[i00 + 1], den[i00 + 1]), t.x);
  const vec2 b = mix(vec2(num[i01], den[i01]), vec2(num[i01 + 1], den[i01 + 1]), t.x);
  return mix(a, b, t.y);
#else
  return vec2(mix(mix(num[i00], num[i00 + 1], t.x), mix(num[i01], num[i01 + 1], t.x), t.y), 0.0);
#endif
}

float field_of_sums(vec2 s) {
#if NORMALIZE
  return s.y > 0.0 ? s.x / s.y : 0.0;
#else
  return s.x;
#endif
}

// The adaptive field anywhere in the slab: the interpolant of the brick containing (i, j)
// (0 in an empty brick).
float adaptive_field(float i, float j, float k) {
  const int level = level_of_tile(tile_of_index(i, u_tiles.x), tile_of_index(j, u_tiles.y));
  if (level < 0) return 0.0;
  return field_of_sums(lattice_sums(level, i, j, k));
}
