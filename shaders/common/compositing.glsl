// Front-to-back emission-absorption compositing, mirroring runtime/core/compositing.h (same
// formulas). Ray state: rgb premultiplied colour, a = opacity A = 1 − T, not the transmittance T
// itself: a faint ray's 1 − T taken at the end from a float T keeps only ~1e-7 absolute (a ray
// of opacity 1e-4 was 3% off after 2000 segments), while A summed from its increments T·(1 − e^−τ)
// keeps float's relative precision, and T = 1 − A stays within ~1e-7 of T.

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
  const float t = 1.0 - ray.a;
  ray.rgb += t * e * weight;
  ray.a += t * sigma * weight;  // T·(1 − e^{−τ})
}

void composite_surface(inout vec4 ray, vec3 colour, float alpha) {
  const float t = 1.0 - ray.a;
  ray.rgb += t * alpha * colour;
  ray.a += t * alpha;
}

float transmittance(vec4 ray) { return 1.0 - ray.a; }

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
