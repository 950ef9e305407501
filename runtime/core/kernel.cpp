#include "runtime/core/kernel.h"

#include <stdexcept>

namespace sphstream::runtime {

KernelType parse_kernel(const std::string& name) {
  if (name == "m4" || name == "cubic") return KernelType::CubicSplineM4;
  if (name == "wendland2" || name == "wendland-c2") return KernelType::WendlandC2;
  throw std::invalid_argument("unknown kernel '" + name + "' (expected m4 or wendland2)");
}

const char* kernel_name(KernelType k) {
  return k == KernelType::CubicSplineM4 ? "m4" : "wendland2";
}

}  // namespace sphstream::runtime
