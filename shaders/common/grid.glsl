// Perspective-grid geometry shared by the resampling and ray-casting shaders, mirroring
// runtime/core/perspective_grid.h: vertex (i, j, k) = z_k (u_i, v_j, 1) with
//   u_i = (2(i+1/2)/columns - 1) tan_x,  v_j = (1 - 2(j+1/2)/rows) tan_y.
// Slice depths come from the host (double precision, narrowed once) in an SSBO:
//   slice_depth[k] = (z_k, z_{k+1} - z_k).
uniform ivec2 u_grid;   // columns, rows
uniform vec2 u_tan;     // tan_x = tan(fov/2)·aspect, tan_y = tan(fov/2)

layout(std430, binding = 4) readonly buffer SliceDepths { vec2 slice_depth[]; };

float grid_u(float i) { return (2.0 * (i + 0.5) / float(u_grid.x) - 1.0) * u_tan.x; }
float grid_v(float j) { return (1.0 - 2.0 * (j + 0.5) / float(u_grid.y)) * u_tan.y; }

// A periodic box (runtime/core/periodic.h): the field is zero at vertices outside it.
uniform int u_box;          // 1: clip to the box
uniform vec3 u_box_origin;  // view-space position of its lower corner
uniform mat3 u_box_axes;    // columns: view-space directions of the world axes
uniform float u_box_size;   // L

bool outside_box(int i, int j, int k) {
  if (u_box == 0) return false;
  const float z = slice_depth[k].x;
  const vec3 c = (vec3(grid_u(float(i)) * z, grid_v(float(j)) * z, z) - u_box_origin) * u_box_axes;
  return any(lessThan(c, vec3(0.0))) || any(greaterThan(c, vec3(u_box_size)));
}

// Depth of continuous slice kc and ∂z/∂k there (PerspectiveGrid::slice_depth, depth_derivative):
// evenly spaced by delta up to z_uniform, geometric with ratio e^{log_ratio} beyond.
vec2 depth_and_derivative(float kc, float z_uniform, float delta, float log_ratio) {
  const float z_near = slice_depth[0].x;
  const float k_u = delta > 0.0 ? (z_uniform - z_near) / delta : 0.0;
  if (delta > 0.0 && kc <= k_u) return vec2(z_near + delta * kc, delta);
  const float z = z_uniform * exp((kc - k_u) * log_ratio);
  return vec2(z, z * log_ratio);
}

// ∇_view f = J^{-T} g for the index-space gradient g at (i, j, continuous slice kc), with J's
// columns (du z, 0, 0), (0, dv z, 0), (u dz, v dz, dz) (PerspectiveGrid::jacobian).
vec3 index_to_view_gradient(int i, int j, vec2 z_dz, vec3 g) {
  const float z = z_dz.x, dzk = z_dz.y;
  const float du = 2.0 * u_tan.x / float(u_grid.x), dv = -2.0 * u_tan.y / float(u_grid.y);
  const float x0 = g.x / (du * z), x1 = g.y / (dv * z);
  const float x2 = (g.z - grid_u(float(i)) * dzk * x0 - grid_v(float(j)) * dzk * x1) / dzk;
  return vec3(x0, x1, x2);
}
