#version 450
// Full-screen triangle for the column-mode level upsampling pass.
void main() {
  const vec2 p = vec2((gl_VertexID == 1) ? 3.0 : -1.0, (gl_VertexID == 2) ? 3.0 : -1.0);
  gl_Position = vec4(p, 0.0, 1.0);
}
