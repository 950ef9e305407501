// SPH kernels, mirroring runtime/core/kernel.h term by term (support 2h; W = w(q)/h^3).
// Needs KERNEL_TYPE defined by the host: 0 = cubic spline M4, 1 = Wendland C2.
#ifndef KERNEL_TYPE
#error "KERNEL_TYPE must be defined (0 = M4, 1 = Wendland C2)"
#endif

const float kInvPi = 0.318309886183790671538;

// w(q): dimensionless profile, zero for q >= 2.
float kernel_w(float q) {
  q = abs(q);
  if (q >= 2.0) return 0.0;
#if KERNEL_TYPE == 0
  const float s = kInvPi;
  if (q < 1.0) return s * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
  float t = 2.0 - q;
  return s * 0.25 * t * t * t;
#else
  const float s = 21.0 / 16.0 * kInvPi;
  float t = 1.0 - 0.5 * q;
  return s * t * t * t * t * (1.0 + 2.0 * q);
#endif
}

// W(r, h) in 1/length^3.
float kernel_W(float r, float h) { return kernel_w(r / h) / (h * h * h); }
