#version 450
// Adds a column-density level (holding the levels above it already) to the next finer one,
// upsampled by 2 as runtime/core/column_splats.h's upsample_weights describe: finer pixel i (centre
// i + 1/2) sits at continuous level coordinate x = (i + 1/2)/2 − 1/2 + o, o the levels' margins'
// offset (upsample_offset), and takes the 8 × 8 level pixels floor(x) − 3 … floor(x) + 4 (inside
// the level, margins included; clamped for safety), weighted by Lagrange interpolation of degree
// 7 in each direction (the cpu renderer sums the same taps rows first).
uniform sampler2D u_level;
uniform vec2 u_level_size;  // the level's pixels, margins included
uniform float u_offset;     // upsample_offset
layout(location = 0) out float o_column;

const int kTaps = 8;

// Lagrange weights through the nodes −3 … 4 at fraction t.
void lagrange(float t, out float w[kTaps]) {
  for (int k = 0; k < kTaps; ++k) {
    float p = 1.0;
    for (int j = 0; j < kTaps; ++j)
      if (j != k) p *= (t - float(j - kTaps / 2 + 1)) / float(k - j);
    w[k] = p;
  }
}

void main() {
  const vec2 x = gl_FragCoord.xy * 0.5 - 0.5 + u_offset;  // the level is twice as coarse
  const vec2 fl = floor(x);
  float wx[kTaps], wy[kTaps];
  lagrange(x.x - fl.x, wx);
  lagrange(x.y - fl.y, wy);
  const ivec2 last = ivec2(u_level_size) - 1;
  int cols[kTaps];
  for (int m = 0; m < kTaps; ++m) cols[m] = clamp(int(fl.x) - kTaps / 2 + 1 + m, 0, last.x);
  float sum = 0.0;
  for (int k = 0; k < kTaps; ++k) {
    const int y = clamp(int(fl.y) - kTaps / 2 + 1 + k, 0, last.y);
    float row = 0.0;
    for (int m = 0; m < kTaps; ++m) row += wx[m] * texelFetch(u_level, ivec2(cols[m], y), 0).r;
    sum += wy[k] * row;
  }
  o_column = sum;
}
