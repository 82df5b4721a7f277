#pragma once
// SPH smoothing kernels with 3D normalisation and support 2h (physics.md 2.4):
//   Wendland C2 (default): W = 21/(16 pi h^3) (1 - q/2)^4 (2q + 1)
//   cubic spline (Monaghan & Lattanzio 1985): W = 1/(pi h^3) {1 - 1.5 q^2 + 0.75 q^3 | 0.25 (2 - q)^3}
// h = numerics.smoothing_ratio * p. Inline: evaluated per neighbour pair in the moving path.
#include <algorithm>
#include <numbers>
#include <string_view>

namespace lpbf::sph {

enum class KernelKind { wendland_c2, cubic_spline };
KernelKind kernel_from_string(std::string_view name);  // throws lpbf::Error naming the choices
std::string_view kernel_name(KernelKind k);

inline constexpr double kKernelSupport = 2.0;  // in units of h, both kernels

// Each kernel: W(r, h) = norm / h^3 * w(q) and dW/dr = norm / h^4 * dw/dq, q = r / h, with w and
// dw/dq written branch-free (max(., 0) instead of ifs) so pair loops vectorise.
struct WendlandC2 {
  static constexpr double norm = 21.0 / (16.0 * std::numbers::pi);
  static double w(double q) {
    const double a = std::max(1.0 - 0.5 * q, 0.0), a2 = a * a;
    return a2 * a2 * (2.0 * q + 1.0);
  }
  static double dw_dq(double q) {
    const double a = std::max(1.0 - 0.5 * q, 0.0);
    return -5.0 * q * a * a * a;
  }
  static double W(double r, double h) { return norm / (h * h * h) * w(r / h); }
  static double dWdr(double r, double h) { return norm / (h * h * h * h) * dw_dq(r / h); }
};

// Cubic spline as (1/pi) [ (2 - q)_+^3 / 4 - (1 - q)_+^3 ] (the two-branch form of physics.md 2.4).
struct CubicSpline {
  static constexpr double norm = 1.0 / std::numbers::pi;
  static double w(double q) {
    const double t = std::max(2.0 - q, 0.0), u = std::max(1.0 - q, 0.0);
    return 0.25 * t * t * t - u * u * u;
  }
  static double dw_dq(double q) {
    const double t = std::max(2.0 - q, 0.0), u = std::max(1.0 - q, 0.0);
    return -0.75 * t * t + 3.0 * u * u;
  }
  static double W(double r, double h) { return norm / (h * h * h) * w(r / h); }
  static double dWdr(double r, double h) { return norm / (h * h * h * h) * dw_dq(r / h); }
};

// Runtime dispatch for set-up code (per pair once, not in the time loop).
double kernel_W(KernelKind k, double r, double h);
double kernel_dWdr(KernelKind k, double r, double h);

}  // namespace lpbf::sph
