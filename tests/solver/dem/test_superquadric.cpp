// Super-quadric geometry against the closed forms and test values of physics.md 9.2, and
// against brute-force numerics that share no code with the closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "solver/dem/superquadric.hpp"

using lpbf::dem::Superquadric;
namespace dem = lpbf::dem;

TEST(Superquadric, VolumeAndInertiaMatchPhysicsTestValues) {
  const Superquadric s{15e-6, 12e-6, 10e-6, 2.5};
  EXPECT_NEAR(dem::volume(s), 9.12887e-15, 1e-5 * 9.12887e-15);
  const auto I = dem::principal_inertia(s, 1.0);
  EXPECT_NEAR(I.x(), 5.07938e-25, 1e-5 * 5.07938e-25);
  EXPECT_NEAR(I.y(), 6.76556e-25, 1e-5 * 6.76556e-25);
  EXPECT_NEAR(I.z(), 7.68152e-25, 1e-5 * 7.68152e-25);
}

TEST(Superquadric, VolumeRatiosAndInertiaCoefficients) {
  const double sphere = 4.0 / 3.0 * std::numbers::pi;
  EXPECT_NEAR(dem::volume({1, 1, 1, 2.0}) / sphere, 1.0, 1e-14);
  EXPECT_NEAR(dem::volume({1, 1, 1, 2.5}) / sphere, 1.21075, 1e-5);
  EXPECT_NEAR(dem::volume({1, 1, 1, 3.0}) / sphere, 1.35996, 1e-5);
  EXPECT_NEAR(dem::inertia_coefficient(2.0), 0.2, 1e-14);
  EXPECT_NEAR(dem::inertia_coefficient(2.5), 0.228036, 1e-6);
  EXPECT_NEAR(dem::inertia_coefficient(3.0), 0.248098, 1e-6);
}

// Midpoint-rule quadrature over the bounding box: independent of the Gamma-function forms.
TEST(Superquadric, ClosedFormsAgreeWithQuadrature) {
  const Superquadric s{1.0, 0.8, 0.6, 3.7};
  const int n = 160;
  double V = 0, Ixx = 0, Izz = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector3d x(s.a * (-1 + (2 * i + 1.0) / n), s.b * (-1 + (2 * j + 1.0) / n),
                                s.c * (-1 + (2 * k + 1.0) / n));
        if (dem::inside_outside(s, x) < 0) {
          V += 1;
          Ixx += x.y() * x.y() + x.z() * x.z();
          Izz += x.x() * x.x() + x.y() * x.y();
        }
      }
  const double cell = 8 * s.a * s.b * s.c / (double(n) * n * n);
  EXPECT_NEAR(V * cell / dem::volume(s), 1.0, 2e-3);
  const auto I = dem::principal_inertia(s, 1.0);
  EXPECT_NEAR(Ixx * cell / I.x(), 1.0, 3e-3);
  EXPECT_NEAR(Izz * cell / I.z(), 1.0, 3e-3);
}

TEST(Superquadric, BoundingRadiusIsTheFarthestSurfacePoint) {
  EXPECT_NEAR(dem::bounding_radius({1, 1, 1, 2.5}), 1.1161, 1e-4);
  EXPECT_NEAR(dem::bounding_radius({1, 1, 1, 3.0}), 1.2009, 1e-4);
  EXPECT_DOUBLE_EQ(dem::bounding_radius({2, 1, 1, 2.0}), 2.0);
  for (const Superquadric s : {Superquadric{1.0, 0.7, 0.4, 2.6}, Superquadric{1.0, 1.0, 0.5, 8.0},
                               Superquadric{0.5, 1.0, 0.9, 2.05}}) {
    double far = 0;
    for (const auto& x : dem::surface_points(s, 20000)) far = std::max(far, x.norm());
    const double r = dem::bounding_radius(s);
    EXPECT_LE(far, r * (1 + 1e-12));
    EXPECT_GT(far, r * (1 - 2e-3)) << "m = " << s.m;
    EXPECT_LE(r, std::sqrt(s.a * s.a + s.b * s.b + s.c * s.c));
  }
}

TEST(Superquadric, SurfacePointsLieOnTheSurface) {
  const Superquadric s{1.0, 0.6, 0.8, 5.0};
  for (const auto& x : dem::surface_points(s, 500)) EXPECT_NEAR(dem::inside_outside(s, x), 0.0, 1e-12);
}

TEST(Superquadric, GaugeGradientAndHessianMatchFiniteDifferences) {
  const Superquadric s{1.0, 0.7, 0.5, 3.3};
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int t = 0; t < 50; ++t) {
    const Eigen::Vector3d x(u(rng), u(rng), u(rng));
    dem::GaugeEval e;
    dem::gauge_eval(s, x, e);
    EXPECT_NEAR(e.g, dem::gauge(s, x), 1e-12);
    const double h = 1e-6;
    for (int i = 0; i < 3; ++i) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      d[i] = h;
      EXPECT_NEAR(e.grad[i], (dem::gauge(s, x + d) - dem::gauge(s, x - d)) / (2 * h), 1e-6);
      dem::GaugeEval ep, em;
      dem::gauge_eval(s, x + d, ep);
      dem::gauge_eval(s, x - d, em);
      const Eigen::Vector3d col = (ep.grad - em.grad) / (2 * h);
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(e.hess(j, i), col[j], 1e-4 * (1 + std::abs(col[j])));
    }
    EXPECT_NEAR((e.hess * x).norm(), 0.0, 1e-10);  // degree-1 homogeneity
    // The F gradient is parallel to the gauge gradient (same level sets).
    const auto gF = dem::inside_outside_gradient(s, x);
    EXPECT_NEAR(gF.normalized().dot(e.grad.normalized()), 1.0, 1e-12);
  }
}

TEST(Superquadric, SupportPointMaximisesTheProjection) {
  const Superquadric s{1.0, 0.8, 0.5, 3.0};
  const auto pts = dem::surface_points(s, 40000);
  std::mt19937_64 rng(9);
  std::normal_distribution<double> n01;
  for (int t = 0; t < 20; ++t) {
    const Eigen::Vector3d d = Eigen::Vector3d(n01(rng), n01(rng), n01(rng)).normalized();
    const auto x = dem::support_point(s, d);
    EXPECT_NEAR(dem::inside_outside(s, x), 0.0, 1e-12);
    double best = -1e9;
    for (const auto& p : pts) best = std::max(best, d.dot(p));
    EXPECT_GE(d.dot(x), best - 1e-12);
    EXPECT_LT(d.dot(x) - best, 5e-3);
  }
  // ellipsoid closed form
  const Superquadric e{2.0, 1.0, 0.5, 2.0};
  EXPECT_NEAR(dem::support_point(e, Eigen::Vector3d(1, 0, 0)).x(), 2.0, 1e-15);
}

TEST(Superquadric, FastLogAndExpAgreeWithLibm) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-700, 700);
  for (int t = 0; t < 100000; ++t) {
    const double x = u(rng);
    EXPECT_NEAR(dem::fast_exp(x) / std::exp(x), 1.0, 1e-15) << x;
    const double y = std::exp(u(rng));
    EXPECT_NEAR(dem::fast_log(y), std::log(y), 1e-15 * std::max(1.0, std::abs(std::log(y)))) << y;
  }
  EXPECT_EQ(dem::fast_exp(-800), 0.0);
  EXPECT_EQ(dem::fast_log(1.0), 0.0);
  EXPECT_NEAR(dem::fast_log(1e-310), std::log(1e-310), 1e-12);
  EXPECT_NEAR(dem::pow_pos(0.3, 2.5), std::pow(0.3, 2.5), 1e-16);
}
