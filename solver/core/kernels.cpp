#include "solver/core/kernels.hpp"

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::sph {

KernelKind kernel_from_string(std::string_view name) {
  if (name == "wendland_c2") return KernelKind::wendland_c2;
  if (name == "cubic_spline") return KernelKind::cubic_spline;
  throw Error(fmt::format("numerics.kernel = \"{}\": expected \"wendland_c2\" or \"cubic_spline\"", name));
}

std::string_view kernel_name(KernelKind k) { return k == KernelKind::wendland_c2 ? "wendland_c2" : "cubic_spline"; }

double kernel_W(KernelKind k, double r, double h) {
  return k == KernelKind::wendland_c2 ? WendlandC2::W(r, h) : CubicSpline::W(r, h);
}

double kernel_dWdr(KernelKind k, double r, double h) {
  return k == KernelKind::wendland_c2 ? WendlandC2::dWdr(r, h) : CubicSpline::dWdr(r, h);
}

}  // namespace lpbf::sph
