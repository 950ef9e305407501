// Transfer-function lookup mirroring runtime/core/transfer_function.h: field value -> t
// (tf_coordinate: linear or log10 over [range_min, range_max]) -> baked RGBA table sampled with
// linear filtering, entry centres at t_i = i/(n-1), clamped to the edge.
uniform sampler1D u_tf;     // TransferFunction::bake(), RGBA32F, read with texelFetch
uniform int u_tf_size;      // n
uniform int u_tf_log;       // 1: log10 scale
uniform float u_tf_offset;  // range_min (or log10 of it)
uniform float u_tf_scale;   // 1/(range_max - range_min) (or of the log10s)

float tf_coordinate(float value) {
  if (u_tf_log != 0) {
    if (!(value > 0.0)) return uintBitsToFloat(0xff800000u);  // -inf: below the range
    return (log(value) * 0.434294481903251828 - u_tf_offset) * u_tf_scale;
  }
  return (value - u_tf_offset) * u_tf_scale;
}

// Linear interpolation done in the shader with full float weights (texture units filter with
// as little as 8 fractional bits, ~1e-5 of the table's step, visible against the reference).
vec4 tf_sample(float t) {
  const float x = (t > 0.0 ? min(t, 1.0) : 0.0) * float(u_tf_size - 1);  // NaN, -inf -> entry 0
  const int i = min(int(x), u_tf_size - 2);
  const float f = x - float(i);
  const vec4 a = texelFetch(u_tf, i, 0), b = texelFetch(u_tf, i + 1, 0);
  return a + f * (b - a);
}
