#pragma once
// Super-quadric grain geometry |x/a|^m + |y/b|^m + |z/c|^m = 1 (physics.md 9.2; Barr 1981).
//
// Two inside-outside functions of a body-frame point x:
//   F(x) = |x/a|^m + |y/b|^m + |z/c|^m - 1          (< 0 inside; physics.md's form)
//   g(x) = (|x/a|^m + |y/b|^m + |z/c|^m)^(1/m)       (the shape's gauge: < 1 inside)
// They have the same level sets (g = (F + 1)^(1/m)). The contact narrow phase works with g
// because it is homogeneous of degree 1 (g(s x) = s g(x)): its gradients stay O(1/a) at any
// m, where F's grow like m |x/a|^(m-1) and make Newton badly scaled for blocky grains.
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace lpbf::dem {

struct Superquadric {
  double a = 0, b = 0, c = 0;  // semi-axes along the body x, y, z [m]
  double m = 2;                // blockiness exponent, >= 2 (2 = ellipsoid)
};

// log and exp for the narrow phase's inner loop: Cephes' rational approximations (Moshier,
// "Methods and Programs for Mathematical Functions", 1989), inlined; ~2 ulp on normal
// numbers. glibc's calls were 30 % of a deposition run.
inline double fast_log(double x) {
  if (!(x >= 0x1.0p-1022) || !(x < HUGE_VAL)) return std::log(x);  // subnormal, 0, inf, NaN
  const auto bits = std::bit_cast<std::uint64_t>(x);
  int e = static_cast<int>((bits >> 52) & 0x7ff) - 1022;
  double f = std::bit_cast<double>((bits & 0x800fffffffffffffULL) | 0x3fe0000000000000ULL);  // [0.5, 1)
  if (f < 0.70710678118654752440) {
    --e;
    f = 2 * f - 1;
  } else {
    f = f - 1;
  }
  const double z = f * f;
  const double p = ((((1.01875663804580931796e-4 * f + 4.97494994976747001425e-1) * f + 4.70579119878881725854e0) * f +
                     1.44989225341610930846e1) * f + 1.79368678507819816313e1) * f + 7.70838733755885391666e0;
  const double q = ((((f + 1.12873587189167450590e1) * f + 4.52279145837532221105e1) * f + 8.29875266912776603211e1) * f +
                    7.11544750618563894466e1) * f + 2.31251620126765340583e1;
  double y = f * (z * p / q);
  y -= e * 2.121944400546905827679e-4;
  y -= 0.5 * z;
  return f + y + e * 0.693359375;
}

inline double fast_exp(double x) {
  if (!(x > -708.0)) return x != x ? x : 0.0;
  if (!(x < 709.0)) return HUGE_VAL;
  const double n = std::floor(1.4426950408889634074 * x + 0.5);
  x -= n * 6.93145751953125e-1;
  x -= n * 1.42860682030941723212e-6;
  const double xx = x * x;
  const double px = x * ((1.26177193074810590878e-4 * xx + 3.02994407707441961300e-2) * xx + 9.99999999999999999910e-1);
  const double qx = ((3.00198505138664455042e-6 * xx + 2.52448340349684104192e-3) * xx + 2.27265548208155028766e-1) * xx +
                    2.00000000000000000009e0;
  const double r = 1.0 + 2.0 * px / (qx - px);
  // times 2^n, in two factors so that n = -1022 ... 1023 stays normal
  const int k = static_cast<int>(n);
  const int k1 = k / 2, k2 = k - k1;
  return r * std::bit_cast<double>(static_cast<std::uint64_t>(k1 + 1023) << 52) *
         std::bit_cast<double>(static_cast<std::uint64_t>(k2 + 1023) << 52);
}

// |u|^e for u >= 0 and e > 0, with 0^e = 0.
inline double pow_pos(double u, double e) { return u > 0 ? fast_exp(e * fast_log(u)) : 0.0; }

inline double inside_outside(const Superquadric& s, const Eigen::Vector3d& x) {
  return pow_pos(std::abs(x.x()) / s.a, s.m) + pow_pos(std::abs(x.y()) / s.b, s.m) +
         pow_pos(std::abs(x.z()) / s.c, s.m) - 1.0;
}

inline Eigen::Vector3d inside_outside_gradient(const Superquadric& s, const Eigen::Vector3d& x) {
  const std::array<double, 3> ax{s.a, s.b, s.c};
  Eigen::Vector3d g;
  for (int i = 0; i < 3; ++i) {
    const double u = std::abs(x[i]) / ax[i];
    g[i] = std::copysign(s.m * pow_pos(u, s.m - 1) / ax[i], x[i]);
  }
  return g;
}

// Gauge g(x) with gradient and Hessian (body frame). With u_i = |x_i|/a_i, S = sum u_i^m:
//   grad g = S^(1/m - 1) u_i^(m-1) sign(x_i)/a_i
//   hess g = (m - 1) [ diag(S^(1/m - 1) u_i^(m-2)/a_i^2) - grad g grad g^T / g ]
// (hess g . x = 0: g is linear along rays). Returns g; x must not be the centre.
struct GaugeEval {
  double g;
  Eigen::Vector3d grad;
  Eigen::Matrix3d hess;
};

// u^(m-2) and S^(1/m) without exp/log where m allows it. m is a grain constant, so the
// branch is the same for every call on a pair and predicts perfectly.
//   m integer (2 ... 16):      u^(m-2) by repeated products; S^(1/m) by sqrt for m = 2, 4, 8,
//                              16, cbrt for m = 3 and 6, one exp/log otherwise.
//   m half-integer (... 8.5):  u^(m-2) = u^(m-2.5) sqrt(u); S^(1/m) by one exp/log.
//   any other m:               exp/log for each of the four powers (fast_exp, fast_log).
// The products differ from exp(e log u) by round-off only (a few ulp).
inline double int_pow(double u, int k) {
  double r = 1.0;
  for (int j = 0; j < k; ++j) r *= u;
  return r;
}

inline double gauge_root(double S, double m) {
  if (m == 2.0) return std::sqrt(S);
  if (m == 3.0) return std::cbrt(S);
  if (m == 4.0) return std::sqrt(std::sqrt(S));
  if (m == 6.0) return std::sqrt(std::cbrt(S));
  if (m == 8.0) return std::sqrt(std::sqrt(std::sqrt(S)));
  if (m == 16.0) return std::sqrt(std::sqrt(std::sqrt(std::sqrt(S))));
  return pow_pos(S, 1.0 / m);
}

inline void gauge_eval(const Superquadric& s, const Eigen::Vector3d& x, GaugeEval& out) {
  const double inv_a[3] = {1.0 / s.a, 1.0 / s.b, 1.0 / s.c};
  double u[3], um2[3];
  for (int i = 0; i < 3; ++i) u[i] = std::abs(x[i]) * inv_a[i];
  const double twice = 2.0 * s.m;
  if (s.m == 2.0) {  // ellipsoids (and the sphere limit): the commonest shape skips the dispatch
    for (int i = 0; i < 3; ++i) um2[i] = 1.0;
  } else if (twice == std::floor(twice) && s.m <= 16.0) {
    const int k = static_cast<int>(twice) / 2 - 2;  // whole part of m - 2
    const bool half = (static_cast<int>(twice) & 1) != 0;
    for (int i = 0; i < 3; ++i) um2[i] = int_pow(u[i], k) * (half ? std::sqrt(u[i]) : 1.0);
  } else {
    for (int i = 0; i < 3; ++i) um2[i] = pow_pos(u[i], s.m - 2.0);
  }
  double S = 0;
  for (int i = 0; i < 3; ++i) S += um2[i] * u[i] * u[i];
  const double g = gauge_root(S, s.m);
  const double Sp = g / S;  // S^(1/m - 1)
  Eigen::Vector3d grad;
  for (int i = 0; i < 3; ++i) grad[i] = std::copysign(Sp * um2[i] * u[i] * inv_a[i], x[i]);
  Eigen::Matrix3d h = -(grad * grad.transpose()) / g;
  for (int i = 0; i < 3; ++i) h(i, i) += Sp * um2[i] * inv_a[i] * inv_a[i];
  out.g = g;
  out.grad = grad;
  out.hess = (s.m - 1.0) * h;
}

inline double gauge(const Superquadric& s, const Eigen::Vector3d& x) {
  return pow_pos(inside_outside(s, x) + 1.0, 1.0 / s.m);
}

// The surface point farthest along direction d (body frame), i.e. the support point:
// maximising d.x on the surface gives x_i = a_i sign(d_i) |a_i d_i|^(q-1) / ||a o d||_q^(q-1)
// with the dual exponent q = m/(m-1). Exact; used for plane (plate, wall) contacts.
Eigen::Vector3d support_point(const Superquadric& s, const Eigen::Vector3d& d);

// Closed forms (physics.md 9.2, Jaklic et al. 2000 for n1 = n2 = m):
//   V = 8 a b c G(1 + 1/m)^3 / G(1 + 3/m)
//   I = M C(m) (b^2 + c^2, a^2 + c^2, a^2 + b^2),  C(m) = G(3/m) G(1 + 3/m) / (G(1/m) G(1 + 5/m))
double volume(const Superquadric& s);
Eigen::Vector3d principal_inertia(const Superquadric& s, double density_kg_per_m3);
double inertia_coefficient(double m);  // C(m)

// Radius of the smallest centred sphere containing the grain. Maximising |x|^2 on the surface
// gives r = ||(a, b, c)||_q with q = 2m/(m - 2) (max(a, b, c) at m = 2); for a = b = c = R
// this is R 3^(1/2 - 1/m) (physics.md 9.2).
double bounding_radius(const Superquadric& s);

// Radius of the sphere with the grain's volume.
double equivalent_radius(const Superquadric& s);

// n points on the surface (body frame), deterministic: a Fibonacci sphere of directions,
// each projected radially onto the surface (x = d / g(d)). For rendering and checks.
std::vector<Eigen::Vector3d> surface_points(const Superquadric& s, int n);

}  // namespace lpbf::dem
