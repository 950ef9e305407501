#version 450
// Column mode: one screen-space quad per particle (6 vertices, pulled by gl_VertexID), covering
// the particle's footprint box in the pixels of one image level. Boxes are computed on the host
// in double (column_splatter.cpp), in level pixel units with y = image row (row 0 at the top):
// the framebuffer's row 0 is image row 0, so no flip is needed on readback.

layout(std430, binding = 0) readonly buffer Positions { vec4 pos_h[]; };  // view xyz, h_eff
layout(std430, binding = 1) readonly buffer Boxes { vec4 box[]; };        // x0, y0, x1, y1
layout(std430, binding = 2) readonly buffer Weights { float weight[]; };  // q_j

uniform int u_first;       // first particle (in the resident window) of this draw
uniform vec2 u_level_size; // level image size in pixels

flat out vec4 v_pos_h;
flat out float v_q;

void main() {
  const int p = u_first + gl_VertexID / 6;
  const int c = gl_VertexID % 6;
  // Two triangles: (0,0) (1,0) (0,1) | (0,1) (1,0) (1,1)
  const vec2 corner = vec2((c == 1 || c == 4 || c == 5) ? 1.0 : 0.0,
                           (c == 2 || c == 3 || c == 5) ? 1.0 : 0.0);
  const vec4 b = box[p];
  const vec2 xy = mix(b.xy, b.zw, corner);
  gl_Position = vec4(xy / u_level_size * 2.0 - 1.0, 0.0, 1.0);
  v_pos_h = pos_h[p];
  v_q = weight[p];
}
