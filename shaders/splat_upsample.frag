#version 450
// Adds a coarse column-density level to the final image by cubic convolution (Catmull–Rom,
// runtime/core/column_splats.h's catmull_rom_weights), centre-aligned: base pixel i (centre
// i + 1/2) sits at continuous level coordinate x = (i + 1/2)/2^L − 1/2 and takes the four level
// pixels floor(x) − 1 … floor(x) + 2, clamped to the edge, rows first (as the cpu renderer).
uniform sampler2D u_level;
uniform float u_inv_scale;  // 1 / 2^L
uniform vec2 u_level_size;  // W_L, H_L
layout(location = 0) out float o_column;

vec4 catmull_rom(float t) {
  const float t2 = t * t;
  return vec4(0.5 * t * ((2.0 - t) * t - 1.0), 0.5 * (t2 * (3.0 * t - 5.0) + 2.0),
              0.5 * t * ((4.0 - 3.0 * t) * t + 1.0), 0.5 * t2 * (t - 1.0));
}

void main() {
  const vec2 x = gl_FragCoord.xy * u_inv_scale - 0.5;
  const vec2 fl = floor(x);
  const vec4 wx = catmull_rom(x.x - fl.x), wy = catmull_rom(x.y - fl.y);
  const ivec2 last = ivec2(u_level_size) - 1;
  int cols[4];
  for (int m = 0; m < 4; ++m) cols[m] = clamp(int(fl.x) - 1 + m, 0, last.x);
  float sum = 0.0;
  for (int k = 0; k < 4; ++k) {
    const int y = clamp(int(fl.y) - 1 + k, 0, last.y);
    const float row = wx[0] * texelFetch(u_level, ivec2(cols[0], y), 0).r +
                      wx[1] * texelFetch(u_level, ivec2(cols[1], y), 0).r +
                      wx[2] * texelFetch(u_level, ivec2(cols[2], y), 0).r +
                      wx[3] * texelFetch(u_level, ivec2(cols[3], y), 0).r;
    sum += wy[k] * row;
  }
  o_column = sum;
}
