#version 450
// Adds a coarse column-density level to the final image: bilinear, centre-aligned. Base pixel i
// (centre i + 1/2) sits at continuous level coordinate (i + 1/2)/2^L - 1/2, i.e. normalised
// texture coordinate ((i + 1/2)/2^L) / W_L; clamp to edge outside.
uniform sampler2D u_level;
uniform float u_inv_scale;  // 1 / 2^L
uniform vec2 u_level_size;  // W_L, H_L
layout(location = 0) out float o_column;

void main() { o_column = texture(u_level, gl_FragCoord.xy * u_inv_scale / u_level_size).r; }
