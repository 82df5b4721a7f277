#include "solver/metrics/summary.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <fmt/core.h>

namespace lpbf::metrics {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Half the side of the cube a particle stands for: extents run to the particles' faces.
double half_side(const double* volume_m3, std::size_t a) { return 0.5 * std::cbrt(volume_m3[a]); }

// Linear interpolation between order statistics (the "type 7" sample quantile).
double quantile_sorted(const std::vector<double>& v, double q) {
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

RateStats stats_over_melted(const std::vector<double>& rate, const std::vector<std::uint8_t>& melted) {
  std::vector<double> v;
  for (std::size_t i = 0; i < rate.size(); ++i)
    if (melted[i]) v.push_back(rate[i]);
  return rate_stats(std::move(v));
}

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json to_json(const RateStats& s) {
  return {{"median", number_or_null(s.median)}, {"p90", number_or_null(s.p90)}, {"max", number_or_null(s.max)},
          {"count", s.count}};
}

nlohmann::json to_json(const PhaseMeans& m) {
  return {{"beta", number_or_null(m.beta)},
          {"alpha_ms", number_or_null(m.alpha_ms)},
          {"alpha_wid", number_or_null(m.alpha_wid)},
          {"alpha_gb", number_or_null(m.alpha_gb)},
          {"volume_m3", m.volume_m3}};
}
}  // namespace

RateStats rate_stats(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double r) { return !std::isfinite(r); }), v.end());
  RateStats s;
  s.count = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.median = quantile_sorted(v, 0.5);
  s.p90 = quantile_sorted(v, 0.9);
  s.max = v.back();
  return s;
}

void classify_regime(MeltPool& m, bool melted_below_surface, const MeltPoolOptions& o) {
  const std::string keyhole = fmt::format("keyhole if depth/width > {:g}", o.keyhole_depth_to_width);
  const std::string lof = o.layer_thickness_m > 0.0
                              ? fmt::format("lack_of_fusion if depth < layer thickness {:g} m; ", o.layer_thickness_m)
                              : std::string{};
  m.regime_criterion = fmt::format("no_melting if nothing below the surface reached the solidus; {}{}; else conduction",
                                   lof, keyhole);
  if (!melted_below_surface)
    m.regime = "no_melting";
  else if (o.layer_thickness_m > 0.0 && m.depth_m < o.layer_thickness_m)
    m.regime = "lack_of_fusion";
  else if (m.depth_m > o.keyhole_depth_to_width * m.width_m)
    m.regime = "keyhole";
  else
    m.regime = "conduction";
}

void PoolLengthTracker::observe(const double* x, const double* y, const double* z, const double* T,
                                const double* volume_m3, const std::uint32_t* index, std::size_t count) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  const auto m = static_cast<std::int64_t>(count);
#pragma omp parallel for schedule(static) reduction(min : lo) reduction(max : hi) if (m > 4096)
  for (std::int64_t k = 0; k < m; ++k) {
    const std::uint32_t a = index[k];
    if (T[a] < solidus_K_ || !footprint_.contains(x[a], y[a], z[a])) continue;
    lo = std::min(lo, x[a] - half_side(volume_m3, a));
    hi = std::max(hi, x[a] + half_side(volume_m3, a));
  }
  if (hi > lo) length_m_ = std::max(length_m_, hi - lo);
}

MeltPool melt_pool(const ParticleGeometry& g, const ThermalHistory& h, const MeltPoolOptions& o,
                   const PoolLengthTracker& length) {
  MeltPool m;
  const auto& peak = h.peak_T_K();
  const auto& melted = h.melted();
  double ylo = std::numeric_limits<double>::infinity(), yhi = -ylo, zlo = ylo, zlo_side = 0.0;
  double plate_ylo = ylo, plate_yhi = -ylo;
  std::size_t below = 0;
  for (std::size_t a = 0; a < g.n; ++a) {
    m.max_T_K = std::max(m.max_T_K, peak[a]);
    if (!melted[a]) continue;
    ++m.melted_particles;
    if (!o.footprint.contains(g.x_m[a], g.y_m[a], g.z_m[a])) {
      ++m.ejected_particles;
      continue;
    }
    m.melted_volume_m3 += g.volume_m3[a];
    if (g.z_m[a] > o.z_surface_m) continue;   // extents count only what lies below the original surface
    ++below;
    const double s = half_side(g.volume_m3, a);
    ylo = std::min(ylo, g.y_m[a] - s);
    yhi = std::max(yhi, g.y_m[a] + s);
    if (g.z_m[a] <= o.z_plate_top_m) {
      plate_ylo = std::min(plate_ylo, g.y_m[a] - s);
      plate_yhi = std::max(plate_yhi, g.y_m[a] + s);
    }
    if (g.z_m[a] - s < zlo) {
      zlo = g.z_m[a] - s;
      zlo_side = s;
    }
  }
  if (below > 0) {
    m.width_m = yhi - ylo;
    m.depth_m = std::max(0.0, o.z_surface_m - zlo);
    if (plate_yhi > plate_ylo) m.plate_width_m = plate_yhi - plate_ylo;
    // A bottom-layer particle's face lies on z_bottom; half a face of slack for thermal expansion.
    m.reached_domain_bottom = zlo <= o.z_bottom_m + 0.5 * zlo_side;
  }
  m.length_m = length.length_m();
  classify_regime(m, below > 0, o);
  return m;
}

CoolingRates cooling_rates(const ThermalHistory& h) {
  CoolingRates c;
  c.transus_to_ms = stats_over_melted(h.rate_transus_to_ms_K_per_s(), h.melted());
  c.solidification = stats_over_melted(h.rate_at_solidification_K_per_s(), h.melted());
  for (auto m : h.melted()) c.melted_particles += m;
  c.thresholds = h.thresholds();
  return c;
}

PhaseSummary phase_summary(const PhaseFractions& f, const double* volume_m3, std::size_t n, const ThermalHistory& h) {
  PhaseSummary s;
  const auto& melted = h.melted();
  auto add = [&](PhaseMeans& m, std::size_t a) {
    const double v = volume_m3[a];
    m.beta += v * f.beta[a];
    m.alpha_ms += v * f.alpha_ms[a];
    m.alpha_wid += v * f.alpha_wid[a];
    m.alpha_gb += v * f.alpha_gb[a];
    m.volume_m3 += v;
  };
  for (std::size_t a = 0; a < n; ++a) {
    add(s.whole, a);
    if (melted[a]) add(s.melted, a);
  }
  for (PhaseMeans* m : {&s.melted, &s.whole}) {
    const double inv = m->volume_m3 > 0.0 ? 1.0 / m->volume_m3 : kNaN;
    m->beta *= inv;
    m->alpha_ms *= inv;
    m->alpha_wid *= inv;
    m->alpha_gb *= inv;
  }
  return s;
}

nlohmann::json to_json(const MeltPool& m) {
  return {{"width_m", m.width_m},
          {"depth_m", m.depth_m},
          {"length_m", m.length_m},
          {"plate_width_m", m.plate_width_m},
          {"max_T_K", m.max_T_K},
          {"melted_volume_m3", m.melted_volume_m3},
          {"melted_particles", m.melted_particles},
          {"ejected_particles", m.ejected_particles},
          {"reached_domain_bottom", m.reached_domain_bottom},
          {"regime", m.regime},
          {"regime_criterion", m.regime_criterion},
          {"definition",
           "melted = peak T >= solidus; width (y) and depth are extents of melted particles below the original "
           "surface, to the particles' faces; plate_width: the width of those at or below the plate top (the fused "
           "track without powder that melted beside it; = width on a bare plate); length = largest x-extent of the "
           "instantaneous T >= solidus region; "
           "melt carried outside the resolved domain (ejected_particles) is in neither; reached_domain_bottom: "
           "melt reached the resolved plate's bottom layer (depth cut off there: deepen domain.plate_thickness_m)"}};
}

nlohmann::json to_json(const CoolingRates& c) {
  nlohmann::json j = to_json(c.transus_to_ms);
  const auto& t = c.thresholds;
  j["definition"] = fmt::format(
      "transus_to_ms: (T_beta - Ms) / (t_Ms - t_beta), T_beta = {:g} K, Ms = {:g} K, on the last cooling pass, "
      "over {} (physics.md section 10, definition 2)",
      t.beta_transus_K, t.martensite_start_K, c.population);
  j["melted_particles"] = c.melted_particles;
  j["at_solidification"] = to_json(c.solidification);
  j["at_solidification"]["definition"] = fmt::format(
      "|dT/dt| leaving the solidus on the last cooling pass: secant from {:g} K to {:g} K, over {} "
      "(physics.md section 10, definition 1)",
      t.solidus_K, t.solidus_K - t.solidification_window_K, c.population);
  return j;
}

nlohmann::json to_json(const PhaseSummary& p) { return {{"melted", to_json(p.melted)}, {"whole", to_json(p.whole)}}; }

}  // namespace lpbf::metrics
