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

namespace {
// Lowest and highest of a set of coordinates; crossings that are NaN (not on the boundary) are skipped.
struct Span {
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  void low(double v) {
    if (v < lo) lo = v;
  }
  void high(double v) {
    if (v > hi) hi = v;
  }
  bool empty() const { return !(hi >= lo); }
  double extent() const { return empty() ? 0.0 : hi - lo; }
};
}  // namespace

void PoolLengthTracker::observe(const ParticleGeometry& g, const double* T, const std::uint32_t* index,
                                std::size_t count) {
  const auto m = static_cast<std::int64_t>(count);
  auto molten = [&](std::uint32_t a) {
    return T[a] >= solidus_K_ && g.z_m[a] <= z_surface_m_ && footprint_.contains(g.x_m[a], g.y_m[a], g.z_m[a]);
  };
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, face_lo = lo, face_hi = -lo;
#pragma omp parallel for schedule(static) reduction(min : lo, face_lo) reduction(max : hi, face_hi) if (m > 4096)
  for (std::int64_t k = 0; k < m; ++k) {
    const std::uint32_t a = index[k];
    if (!molten(a)) continue;
    lo = std::min(lo, g.x_m[a]);
    hi = std::max(hi, g.x_m[a]);
    face_lo = std::min(face_lo, g.x_m[a] - half_side(g.volume_m3, a));
    face_hi = std::max(face_hi, g.x_m[a] + half_side(g.volume_m3, a));
  }
  if (!(hi >= lo)) return;
  length_particles_m_ = std::max(length_particles_m_, face_hi - face_lo);
  // A crossing lies within the kernel support of its particle (a face within half a side, less
  // than the support): only molten particles that close to the extreme centres can set the ends.
  const double reach = g.neighbours.radius_m;
  double c_lo = lo, c_hi = hi;   // the extreme centres bound the crossings from inside
#pragma omp parallel for schedule(static) reduction(min : c_lo) reduction(max : c_hi) if (m > 4096)
  for (std::int64_t k = 0; k < m; ++k) {
    const std::uint32_t a = index[k];
    const bool near_lo = g.x_m[a] <= lo + reach, near_hi = g.x_m[a] >= hi - reach;
    if (!(near_lo || near_hi) || !molten(a)) continue;
    const Partners p = partners(g, footprint_, a);
    if (near_lo)
      if (const double c = crossing(g, p, T, solidus_K_, a, direction(0, -1)); c < c_lo) c_lo = c;
    if (near_hi)
      if (const double c = crossing(g, p, T, solidus_K_, a, direction(0, +1)); c > c_hi) c_hi = c;
  }
  length_m_ = std::max(length_m_, c_hi - c_lo);
}

MeltPool melt_pool(const ParticleGeometry& g, const ThermalHistory& h, const MeltPoolOptions& o,
                   const PoolLengthTracker& length) {
  MeltPool m;
  const auto& peak = h.peak_T_K();
  const auto& melted = h.melted();
  const double solidus = h.thresholds().solidus_K;
  // Particle extents (to the faces) and crossing extents of the peak T at the solidus.
  Span y_face, plate_y_face, z_face, y_cross, plate_y_cross, z_cross;
  double zlo_side = 0.0;
  std::size_t below = 0;
  const bool sites = h.tracks_melt_sites();
  for (std::size_t a = 0; a < g.n; ++a) {
    m.max_T_K = std::max(m.max_T_K, peak[a]);
    if (!melted[a]) continue;
    ++m.melted_particles;
    if (!o.footprint.contains(g.x_m[a], g.y_m[a], g.z_m[a])) {
      ++m.ejected_particles;
      continue;
    }
    m.melted_volume_m3 += g.volume_m3[a];
    const double s = half_side(g.volume_m3, a);
    // A particle that moved more than half its side since it melted is counted where it melted:
    // melt that flowed off and froze elsewhere (a film over the cold plate, a droplet landed
    // beside the track) did not fuse what it rests on. Its partners are the current
    // configuration's, so it bounds the crossings by its melt site alone.
    double y = g.y_m[a], z = g.z_m[a];
    bool moved = false;
    if (sites && !std::isnan(h.melt_site_x_m()[a])) {
      const double dx = g.x_m[a] - h.melt_site_x_m()[a], dy = y - h.melt_site_y_m()[a], dz = z - h.melt_site_z_m()[a];
      if (dx * dx + dy * dy + dz * dz > s * s) {
        moved = true;
        y = h.melt_site_y_m()[a];
        z = h.melt_site_z_m()[a];
        ++m.moved_melted_particles;
      }
    }
    if (z > o.z_surface_m) continue;   // extents count only what lies below the original surface
    ++below;
    const bool in_plate = z <= o.z_plate_top_m;
    y_face.low(y - s);
    y_face.high(y + s);
    if (in_plate) {
      plate_y_face.low(y - s);
      plate_y_face.high(y + s);
    }
    if (z - s < z_face.lo) zlo_side = s;
    z_face.low(z - s);
    // The extreme centres bound the crossings from inside (a boundary particle whose partner is
    // melted but not counted, e.g. above the surface, leaves no crossing).
    for (Span* w : {&y_cross, in_plate ? &plate_y_cross : nullptr}) {
      if (!w) continue;
      w->low(y);
      w->high(y);
    }
    z_cross.low(z);
    if (moved) continue;
    const Partners p = partners(g, o.footprint, a);
    const double ylo = crossing(g, p, peak.data(), solidus, a, direction(1, -1));
    const double yhi = crossing(g, p, peak.data(), solidus, a, direction(1, +1));
    for (Span* w : {&y_cross, in_plate ? &plate_y_cross : nullptr}) {
      if (!w) continue;
      w->low(ylo);
      w->high(yhi);
    }
    z_cross.low(crossing(g, p, peak.data(), solidus, a, direction(2, -1)));
  }
  if (below > 0) {
    m.width_m = y_cross.extent();
    m.width_particles_m = y_face.extent();
    m.depth_m = std::max(0.0, o.z_surface_m - z_cross.lo);
    m.depth_particles_m = std::max(0.0, o.z_surface_m - z_face.lo);
    m.plate_width_m = plate_y_cross.extent();
    m.plate_width_particles_m = plate_y_face.extent();
    // A bottom-layer particle's face lies on z_bottom; half a face of slack for thermal expansion.
    m.reached_domain_bottom = z_face.lo <= o.z_bottom_m + 0.5 * zlo_side;
  }
  m.length_m = length.length_m();
  m.length_particles_m = length.length_particles_m();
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
          {"width_particles_m", m.width_particles_m},
          {"depth_particles_m", m.depth_particles_m},
          {"length_particles_m", m.length_particles_m},
          {"plate_width_particles_m", m.plate_width_particles_m},
          {"max_T_K", m.max_T_K},
          {"melted_volume_m3", m.melted_volume_m3},
          {"melted_particles", m.melted_particles},
          {"ejected_particles", m.ejected_particles},
          {"moved_melted_particles", m.moved_melted_particles},
          {"reached_domain_bottom", m.reached_domain_bottom},
          {"regime", m.regime},
          {"regime_criterion", m.regime_criterion},
          {"definition",
           "melted = peak T >= solidus; width (y) and depth: extents of the melted particles below the original "
           "surface, each run on to where the peak T crosses the solidus by linear interpolation between a boundary "
           "particle and the next particle beyond it along the axis (its lattice line; off the lattice the nearest "
           "neighbour in a 30-degree cone within the kernel support), or to the particle's face where there is none; "
           "plate_width: the same for those at or below the plate top (the fused track without powder that melted "
           "beside it; = width on a bare plate); length = largest x-extent of the instantaneous T >= solidus region below the "
           "original surface (spatter in flight is not pool), to its solidus crossings the same way; *_particles_m: the same extents to the faces of the extreme "
           "particles (steps of the spacing); melt carried outside the resolved domain (ejected_particles) is in "
           "none; with moving geometry a melted particle that moved more than half its side since it first melted is "
           "counted at its melt site (moved_melted_particles; melt that flowed off and froze elsewhere fused nothing "
           "there) and bounds the crossings by that site alone; reached_domain_bottom: melt reached the resolved plate's bottom layer (depth cut off there: "
           "deepen domain.plate_thickness_m)"}};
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
