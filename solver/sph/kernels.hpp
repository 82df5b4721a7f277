#pragma once
// SPH smoothing kernels with 3D normalisation and support 2h (physics.md 2.4):
//   Wendland C2 (default): W = 21/(16 pi h^3) (1 - q/2)^4 (2q + 1)
//   cubic spline (Monaghan & Lattanzio 1985): W = 1/(pi h^3) {1 - 1.5 q^2 + 0.75 q^3 | 0.25 (2 - q)^3}
// h = numerics.smoothing_ratio * p. Inline: evaluated per neighbour pair in the moving path.
#include <numbers>
#include <string_view>

namespace lpbf::sph {

enum class KernelKind { wendland_c2, cubic_spline };
KernelKind kernel_from_string(std::string_view name);  // throws lpbf::Error naming the choices
std::string_view kernel_name(KernelKind k);

inline constexpr double kKernelSupport = 2.0;  // in units of h, both kernels

struct WendlandC2 {
  static double W(double r, double h) {
    const double q = r / h;
    if (q >= 2.0) return 0.0;
    const double a = 1.0 - 0.5 * q;
    const double a2 = a * a;
    return 21.0 / (16.0 * std::numbers::pi * h * h * h) * a2 * a2 * (2.0 * q + 1.0);
  }
  static double dWdr(double r, double h) {
    const double q = r / h;
    if (q >= 2.0) return 0.0;
    const double a = 1.0 - 0.5 * q;
    return 21.0 / (16.0 * std::numbers::pi * h * h * h * h) * (-5.0 * q) * a * a * a;
  }
};

struct CubicSpline {
  static double W(double r, double h) {
    const double q = r / h;
    const double s = 1.0 / (std::numbers::pi * h * h * h);
    if (q < 1.0) return s * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
    if (q < 2.0) return s * 0.25 * (2.0 - q) * (2.0 - q) * (2.0 - q);
    return 0.0;
  }
  static double dWdr(double r, double h) {
    const double q = r / h;
    const double s = 1.0 / (std::numbers::pi * h * h * h * h);
    if (q < 1.0) return s * (-3.0 * q + 2.25 * q * q);
    if (q < 2.0) return s * (-0.75 * (2.0 - q) * (2.0 - q));
    return 0.0;
  }
};

// Runtime dispatch for set-up code (per pair once, not in the time loop).
double kernel_W(KernelKind k, double r, double h);
double kernel_dWdr(KernelKind k, double r, double h);

}  // namespace lpbf::sph
