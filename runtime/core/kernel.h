// SPH smoothing kernels, the one place their math lives on the CPU (shaders/common/kernel.glsl
// mirrors it; a CPU-vs-GL test keeps the two equal).
//
// Convention (DESIGN.md): support radius 2h. W(r, h) = w(r/h) / h^3 with the dimensionless
// profile w(q), q = r/h, zero for q >= 2, normalised so that  ∫ W dV = 1.
//   cubic spline M4:  w = (1/π) · { 1 - 1.5 q² + 0.75 q³   (q < 1);  0.25 (2 - q)³   (1 <= q < 2) }
//   Wendland C2:      w = (21/(16π)) · (1 - q/2)⁴ (1 + 2q)                          (q < 2)
#pragma once

#include <numbers>
#include <string>

namespace sphstream::runtime {

enum class KernelType { CubicSplineM4 = 0, WendlandC2 = 1 };

KernelType parse_kernel(const std::string& name);  // "m4" | "wendland2"; throws on others
const char* kernel_name(KernelType k);

constexpr double kKernelSupport = 2.0;  // in units of h

// w(q): dimensionless kernel profile.
constexpr double kernel_w(KernelType k, double q) {
  if (q < 0) q = -q;
  if (q >= 2.0) return 0.0;
  if (k == KernelType::CubicSplineM4) {
    constexpr double s = 1.0 / std::numbers::pi;
    if (q < 1.0) return s * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
    const double t = 2.0 - q;
    return s * 0.25 * t * t * t;
  }
  constexpr double s = 21.0 / (16.0 * std::numbers::pi);
  const double t = 1.0 - 0.5 * q;
  return s * t * t * t * t * (1.0 + 2.0 * q);
}

// dw/dq, for analytic gradients: ∇W = (dw/dq)(q) / h^4 · r̂.
constexpr double kernel_dw_dq(KernelType k, double q) {
  if (q < 0) q = -q;
  if (q >= 2.0) return 0.0;
  if (k == KernelType::CubicSplineM4) {
    constexpr double s = 1.0 / std::numbers::pi;
    if (q < 1.0) return s * (-3.0 * q + 2.25 * q * q);
    const double t = 2.0 - q;
    return -s * 0.75 * t * t;
  }
  constexpr double s = 21.0 / (16.0 * std::numbers::pi);
  const double t = 1.0 - 0.5 * q;
  // d/dq [t^4 (1+2q)] = -2 t^3 (1+2q) + 2 t^4 = -5 q t^3
  return s * (-5.0 * q * t * t * t);
}

// W(r, h) in 1/length³.
constexpr double kernel_W(KernelType k, double r, double h) {
  return kernel_w(k, r / h) / (h * h * h);
}

// Kernel second moment per h²: c_W = ∫ W(r,h) r² dV / h² = 4π ∫ q⁴ w(q) dq, the quantity the
// LOD merge matches. Closed forms (polynomial integrals): M4 9/10, Wendland C2 4/5; a test checks
// both by quadrature.
constexpr double kernel_variance(KernelType k) {
  return k == KernelType::CubicSplineM4 ? 0.9 : 0.8;
}

}  // namespace sphstream::runtime
