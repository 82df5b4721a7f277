#include "solver/metrics/eagar_tsai.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::metrics {

namespace {

// Gauss-Kronrod 7/15 nodes and weights on [-1, 1] (Kronrod 1965; the QUADPACK qk15 table).
constexpr std::array<double, 8> kXgk = {0.991455371120812639206854697526329, 0.949107912342758524526189684047851,
                                        0.864864423359769072789712788640926, 0.741531185599394439863864773280788,
                                        0.586087235467691130294144845693013, 0.405845151377397166906606412076961,
                                        0.207784955007898467600689403773245, 0.000000000000000000000000000000000};
constexpr std::array<double, 8> kWgk = {0.022935322010529224963732008058970, 0.063092092629978553290700663189204,
                                        0.104790010322250183839876322541518, 0.140653259715525918745189590510238,
                                        0.169004726639267902826583426598550, 0.190350578064785409913256402421014,
                                        0.204432940075298892414161999234649, 0.209482141084727828012999174891714};
constexpr std::array<double, 4> kWg = {0.129484966168869693270611432679082, 0.279705391489276667901467771423780,
                                       0.381830050505118944950369775488975, 0.417959183673469387755102040816327};

// One 15-point Kronrod estimate of the integral of f over [a, b] and its difference to the
// embedded 7-point Gauss rule.
template <class F>
std::pair<double, double> gk15(const F& f, double a, double b) {
  const double c = 0.5 * (a + b), h = 0.5 * (b - a);
  const double fc = f(c);
  double k = fc * kWgk[7], g = fc * kWg[3];
  for (int j = 0; j < 7; ++j) {
    const double f1 = f(c - h * kXgk[j]), f2 = f(c + h * kXgk[j]);
    k += kWgk[j] * (f1 + f2);
    if (j % 2 == 1) g += kWg[j / 2] * (f1 + f2);
  }
  return {k * h, std::abs((k - g) * h)};
}

template <class F>
double refine(const F& f, double a, double b, std::pair<double, double> estimate, double tol, int depth) {
  if (estimate.second <= tol || depth >= 40) return estimate.first;
  const double m = 0.5 * (a + b);
  return refine(f, a, m, gk15(f, a, m), 0.5 * tol, depth + 1) + refine(f, m, b, gk15(f, m, b), 0.5 * tol, depth + 1);
}

// Integral over the sorted break points to a relative tolerance of the first-pass estimate; the
// first pass is kept as the top level of the refinement (at most 16 break points).
template <class F>
double integrate(const F& f, const std::vector<double>& breaks, double rel_tol) {
  std::array<std::pair<double, double>, 16> first{};
  const std::size_t n = std::min<std::size_t>(breaks.size(), first.size() + 1) - 1;
  double rough = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    first[i] = gk15(f, breaks[i], breaks[i + 1]);
    rough += std::abs(first[i].first);
  }
  const double tol = (rel_tol * rough + 1e-300) / static_cast<double>(n);
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) sum += refine(f, breaks[i], breaks[i + 1], first[i], tol, 0);
  return sum;
}

// Bisection for f(a) and f(b) of opposite sign, to a bracket of tol_m (positions: 1 nm is 1e-5 of
// any melt-pool dimension, far below what the summaries report).
template <class F>
double bisect(const F& f, double a, double b, double tol_m = 1e-9) {
  double fa = f(a);
  for (int i = 0; i < 200 && std::abs(b - a) > tol_m; ++i) {
    const double m = 0.5 * (a + b), fm = f(m);
    if ((fm > 0.0) == (fa > 0.0)) {
      a = m;
      fa = fm;
    } else {
      b = m;
    }
  }
  return 0.5 * (a + b);
}

// Golden-section search for the maximum of a unimodal f on [a, b]; returns the argmax.
template <class F>
double golden_max(const F& f, double a, double b, double tol) {
  const double r = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - r * (b - a), d = a + r * (b - a), fc = f(c), fd = f(d);
  while (b - a > tol) {
    if (fc > fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - r * (b - a);
      fc = f(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + r * (b - a);
      fd = f(d);
    }
  }
  return 0.5 * (a + b);
}

constexpr double kRelTol = 1e-9;

}  // namespace

EagarTsai::EagarTsai(const EagarTsaiInputs& in) : in_(in) {
  auto positive = [](double v, const char* what) {
    if (!(v > 0.0) || !std::isfinite(v)) throw Error(fmt::format("analytic (Eagar-Tsai): {} must be > 0, got {}", what, v));
  };
  positive(in.speed_m_per_s, "laser.speed_m_per_s");
  positive(in.beam_radius_m, "the beam radius (laser.spot_diameter_m / 2)");
  positive(in.conductivity_W_per_mK, "the conductivity");
  positive(in.volumetric_heat_J_per_m3K, "rho c");
  if (!(in.absorbed_power_W >= 0.0)) throw Error(fmt::format("analytic (Eagar-Tsai): absorbed power must be >= 0, got {}", in.absorbed_power_W));
  alpha_ = in.conductivity_W_per_mK / in.volumetric_heat_J_per_m3K;
  sigma2_ = 0.25 * in.beam_radius_m * in.beam_radius_m;   // exp(-2 r^2 / w^2) = exp(-r^2 / (2 s^2)), s = w/2
  prefactor_ = in.absorbed_power_W / (std::numbers::pi * in.volumetric_heat_J_per_m3K * std::sqrt(std::numbers::pi * alpha_));
}

namespace {
// Break points in u = sqrt(time since emission): the near-field scale of the point, the moment
// the source passed its x (u*), and a cut-off where the integrand is below e^-60 of its size.
std::vector<double> breaks_for(double xi, double y, double z, double v, double alpha, double sigma2) {
  const double near = std::sqrt((xi * xi + y * y + z * z + sigma2) / (4.0 * alpha));
  const double ustar = xi < 0.0 ? std::sqrt(-xi / v) : 0.0;
  const double base = std::max(near, ustar);
  double delta = 16.0 * std::sqrt(alpha) / v;
  auto exponent = [&](double u) {
    const double s = xi + v * u * u;
    return s * s / (4.0 * alpha * u * u + 2.0 * sigma2);
  };
  while (exponent(base + delta) < 60.0) delta *= 2.0;
  std::vector<double> b = {0.0};
  for (double f : {1.0 / 64, 1.0 / 16, 0.25, 1.0}) b.push_back(near * f);
  if (ustar > 0.0) b.push_back(ustar);
  b.push_back(base + 0.25 * delta);
  b.push_back(base + delta);
  std::sort(b.begin(), b.end());
  b.erase(std::unique(b.begin(), b.end()), b.end());
  return b;
}
}  // namespace

double EagarTsai::temperature_K(double xi, double y, double z) const {
  const double v = in_.speed_m_per_s, a = alpha_, s2 = sigma2_;
  auto f = [&](double u) {
    const double u2 = u * u, lat = 4.0 * a * u2 + 2.0 * s2, s = xi + v * u2;
    const double vert = z == 0.0 ? 0.0 : z * z / (4.0 * a * u2);
    return std::exp(-(s * s + y * y) / lat - vert) / (2.0 * a * u2 + s2);
  };
  return in_.ambient_T_K + prefactor_ * integrate(f, breaks_for(xi, y, z, v, a, s2), kRelTol);
}

double EagarTsai::heating_rate_K_per_s(double xi, double y, double z) const {
  const double v = in_.speed_m_per_s, a = alpha_, s2 = sigma2_;
  // d/dxi under the integral: the exponent's derivative is -2 (xi + v u^2) / lat.
  auto f = [&](double u) {
    const double u2 = u * u, lat = 4.0 * a * u2 + 2.0 * s2, s = xi + v * u2;
    const double vert = z == 0.0 ? 0.0 : z * z / (4.0 * a * u2);
    return -2.0 * s / lat * std::exp(-(s * s + y * y) / lat - vert) / (2.0 * a * u2 + s2);
  };
  return -v * prefactor_ * integrate(f, breaks_for(xi, y, z, v, a, s2), kRelTol);
}

double EagarTsai::peak_xi_m(double y, double z) const {
  // A point at distance R from the track peaks once heat has diffused to it: at most ~ v R^2 / alpha
  // behind the beam, plus the beam's own extent.
  const double R2 = y * y + z * z, w = in_.beam_radius_m, v = in_.speed_m_per_s;
  const double lo = -(4.0 * w + 20.0 * alpha_ / v + v * R2 / alpha_), hi = w;
  return golden_max([&](double xi) { return temperature_K(xi, y, z); }, lo, hi, 1e-4 * w);
}

double EagarTsai::trailing_xi_m(double T_K, double y, double z) const { return trailing_from(T_K, y, z, peak_xi_m(y, z)); }

double EagarTsai::trailing_from(double T_K, double y, double z, double xp) const {
  if (temperature_K(xp, y, z) <= T_K) return std::numeric_limits<double>::quiet_NaN();
  double step = in_.beam_radius_m + alpha_ / in_.speed_m_per_s, lo = xp - step;
  while (temperature_K(lo, y, z) > T_K) lo = xp - (step *= 2.0);
  return bisect([&](double xi) { return temperature_K(xi, y, z) - T_K; }, lo, xp);
}

double EagarTsai::centreline_cooling_rate_K_per_s(double T_K) const {
  return -heating_rate_K_per_s(trailing_xi_m(T_K), 0.0, 0.0);
}

double EagarTsai::half_extent_m(double xi, double melt_K, bool depth) const {
  auto T = [&](double r) { return depth ? temperature_K(xi, 0.0, r) : temperature_K(xi, r, 0.0); };
  if (T(0.0) <= melt_K) return 0.0;
  double hi = in_.beam_radius_m;
  while (T(hi) > melt_K) hi *= 2.0;
  return bisect([&](double r) { return T(r) - melt_K; }, 0.0, hi);
}

EagarTsaiMeltPool EagarTsai::melt_pool(double melt_K) const {
  EagarTsaiMeltPool m;
  m.peak_xi_m = peak_xi_m(0.0, 0.0);
  m.max_T_K = temperature_K(m.peak_xi_m, 0.0, 0.0);
  if (m.max_T_K <= melt_K) return m;
  auto centre = [&](double xi) { return temperature_K(xi, 0.0, 0.0) - melt_K; };
  double step = in_.beam_radius_m, front = m.peak_xi_m + step;
  while (centre(front) > 0.0) front = m.peak_xi_m + (step *= 2.0);
  front = bisect(centre, m.peak_xi_m, front);
  const double tail = trailing_xi_m(melt_K);
  m.length_m = front - tail;
  // Widest and deepest slice: coarse scan of the pool, then golden refinement around the best.
  auto widest = [&](bool depth) {
    constexpr int n = 24;
    int best = 0;
    double best_r = 0.0;
    for (int i = 0; i <= n; ++i) {
      const double r = half_extent_m(tail + (front - tail) * i / n, melt_K, depth);
      if (r > best_r) best_r = r, best = i;
    }
    const double h = (front - tail) / n;
    const double xi = golden_max([&](double x) { return half_extent_m(x, melt_K, depth); },
                                 tail + h * std::max(0, best - 1), tail + h * std::min(n, best + 1), 1e-3 * h);
    return std::max(best_r, half_extent_m(xi, melt_K, depth));
  };
  m.width_m = 2.0 * widest(false);
  m.depth_m = widest(true);
  // Melted cross-section: for each y, the deepest z whose peak T reaches melt_K (Gauss-Legendre in y).
  // The boundary z_max(y) ends like sqrt(W/2 - y); y = (W/2)(1 - s^2) makes the integrand smooth.
  auto peak_T = [&](double y, double z) { return temperature_K(peak_xi_m(y, z), y, z); };
  constexpr std::array<double, 4> gx = {0.183434642495650, 0.525532409916329, 0.796666477413627, 0.960289856497536};
  constexpr std::array<double, 4> gw = {0.362683783378362, 0.313706645877887, 0.222381034453374, 0.101228536290376};
  const double half_w = 0.5 * m.width_m, z_hi = 1.5 * m.depth_m + in_.beam_radius_m;
  double area = 0.0;
  for (int side = -1; side <= 1; side += 2)
    for (int k = 0; k < 4; ++k) {
      const double s = 0.5 * (1.0 + side * gx[k]), y = half_w * (1.0 - s * s);
      const double zmax = peak_T(y, 0.0) <= melt_K ? 0.0 : bisect([&](double z) { return peak_T(y, z) - melt_K; }, 0.0, z_hi);
      area += 0.5 * gw[k] * zmax * 2.0 * half_w * s;
    }
  m.cross_section_m2 = 2.0 * area;   // both sides of the centreline
  return m;
}

CoolingRates EagarTsai::cooling_rates(const ThermalThresholds& th, int grid) const {
  const EagarTsaiMeltPool pool = melt_pool(th.solidus_K);
  std::vector<double> transus, solid;
  CoolingRates c;
  c.thresholds = th;
  c.population = fmt::format("a {0}x{0} grid of material points over the melted half cross-section (quasi-steady)", grid);
  const double v = in_.speed_m_per_s;
  for (int i = 0; i < grid && pool.width_m > 0.0; ++i)
    for (int j = 0; j < grid; ++j) {
      const double y = 0.5 * pool.width_m * (i + 0.5) / grid, z = pool.depth_m * (j + 0.5) / grid;
      const double xp = peak_xi_m(y, z);
      if (temperature_K(xp, y, z) < th.solidus_K) continue;
      ++c.melted_particles;
      // Material passes xi from high to low: the crossing positions are behind the peak.
      auto rate = [&](double hi_K, double lo_K) {
        return (hi_K - lo_K) * v / (trailing_from(hi_K, y, z, xp) - trailing_from(lo_K, y, z, xp));
      };
      transus.push_back(rate(th.beta_transus_K, th.martensite_start_K));
      solid.push_back(rate(th.solidus_K, th.solidus_K - th.solidification_window_K));
    }
  c.transus_to_ms = rate_stats(std::move(transus));
  c.solidification = rate_stats(std::move(solid));
  return c;
}

nlohmann::json EagarTsai::summary(const ThermalThresholds& th, double track_length_m, const MeltPoolOptions& o) const {
  const EagarTsaiMeltPool p = melt_pool(th.solidus_K);
  MeltPool m;
  m.width_m = p.width_m;
  m.depth_m = p.depth_m;
  m.length_m = p.length_m;
  m.max_T_K = p.max_T_K;
  m.melted_volume_m3 = p.cross_section_m2 * track_length_m;
  classify_regime(m, p.width_m > 0.0, o);
  nlohmann::json j = {{"melt_pool", to_json(m)}, {"cooling_rate_K_per_s", to_json(cooling_rates(th))}};
  j["melt_pool"].erase("melted_particles");
  j["melt_pool"]["definition"] =
      "Eagar-Tsai quasi-steady field, constant properties: region whose peak T reached the solidus; width, depth "
      "and length of the solidus isotherm; melted volume = melted cross-section x track length";
  j["melt_pool"]["cross_section_m2"] = p.cross_section_m2;
  return j;
}

}  // namespace lpbf::metrics
