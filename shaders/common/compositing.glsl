// Front-to-back emission-absorption compositing, mirroring runtime/core/compositing.h (same
// formulas, same order of operations). Ray state: rgb premultiplied colour, a = transmittance T.

// e^x − 1 without cancellation (GLSL has no expm1): Kahan's (u − 1)·x / ln u, accurate to a few
// ulp in float, where the naive exp(x) − 1 loses log10(1/|x|) digits for small |x|.
float expm1_accurate(float x) {
  const float u = exp(x);
  if (u == 1.0) return x;
  const float um1 = u - 1.0;
  if (um1 == -1.0) return -1.0;
  return um1 * x / log(u);
}

// Segment of length L with constant emission e and extinction sigma, integrated exactly.
void composite_segment(inout vec4 ray, vec3 e, float sigma, float len) {
  float tau = sigma * len;
  // (1 - e^{-tau})/sigma, with its series near tau = 0 (no 0/0, no cancellation).
  float weight = tau > 1e-4 ? -expm1_accurate(-tau) / sigma : len * (1.0 - 0.5 * tau);
  ray.rgb += ray.a * e * weight;
  ray.a *= exp(-tau);
}

void composite_surface(inout vec4 ray, vec3 colour, float alpha) {
  ray.rgb += ray.a * alpha * colour;
  ray.a *= 1.0 - alpha;
}

// Blinn–Phong with a headlight (ĥ = l̂), constants and terms as compositing.h.
const float kAmbient = 0.15, kDiffuse = 0.6, kSpecular = 0.25, kShininess = 32.0;

vec3 blinn_phong(vec3 base, float n_dot_l) {
  const float nl = abs(n_dot_l);
  const float diffuse = kAmbient + kDiffuse * nl;
  const float specular = nl > 0.0 ? kSpecular * pow(nl, kShininess) : 0.0;
  return base * diffuse + specular;
}

// Coverage fade (compositing.h): smoothstep of C over [0, kCoverageFull].
const float kCoverageFull = 0.5;

float coverage_fade(float coverage) {
  const float x = clamp(coverage / kCoverageFull, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

float segment_opacity(float alpha, float c0, float c1) {
  return alpha * coverage_fade(0.5 * (c0 + c1));
}

float crossing_opacity(float opacity, float c0, float c1, float f) {
  return opacity * coverage_fade((1.0 - f) * c0 + f * c1);
}
