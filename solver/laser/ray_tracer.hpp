#pragma once
// Ray-traced deposition of a Gaussian beam onto particles (physics.md section 8):
// vertical rays on a square grid (pitch <= p/2) over r <= extent_radii * w around the beam centre,
// ray powers I(r_i) pitch^2 renormalised so they sum to P exactly; each ray is absorbed (single
// hit, fraction A) by the first particle it meets going down: the particle whose capture sphere
// (radius capture_radius_m, default the spacing p, centred on the particle) the ray enters
// highest, i.e. max over particles with axis distance d <= p of z + sqrt(p^2 - d^2). Rays that
// meet no particle are missed: absorbed + A * missed = A * P always.
//
// Geometry is hashed in (x, y) columns; index() is called only when positions change (once for a
// frozen bed). deposit() allocates nothing and is OpenMP-parallel over rays, deterministic.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "solver/laser/beam.hpp"
#include "solver/laser/scan_path.hpp"

namespace lpbf::laser {

struct RayGridOptions {
  double capture_radius_m;      // p: a ray hits a particle whose centre is within this of its axis
  double pitch_m = 0.0;         // ray spacing; 0 -> capture_radius_m / 2
  double extent_radii = 3.0;    // rays cover r <= extent_radii * w (3w keeps 1 - 1.5e-8 of P)
};

struct DepositResult {
  double incident_W = 0.0;   // power of all rays (= P * scale)
  double absorbed_W = 0.0;   // added to q_W
  double missed_W = 0.0;     // incident power of rays that hit no particle
  std::size_t rays = 0, rays_hit = 0;
};

class RayTracer {
 public:
  // Builds the ray template for this beam (throws lpbf::Error on non-positive sizes).
  RayTracer(const Beam& beam, const RayGridOptions& options);

  // Hash the particle centres (arrays of length n). Call again only when positions change.
  void index(const double* x_m, const double* y_m, const double* z_m, std::size_t n);

  // ADD absorbed power [W] per particle into q_W (length n of the last index()), for a beam centred
  // at `centre`; every ray power is multiplied by `scale` (e.g. the on-fraction of a step).
  DepositResult deposit(Point2 centre, double* q_W, double scale = 1.0) const;

  const Beam& beam() const { return beam_; }
  std::size_t ray_count() const { return ray_dx_.size(); }
  double pitch_m() const { return pitch_m_; }
  std::size_t indexed_particles() const { return n_; }

 private:
  // Index of the particle ray (X, Y) hits, or -1.
  std::int64_t trace(double X, double Y) const;

  Beam beam_;
  double capture_m_, pitch_m_;
  // Ray template relative to the beam centre, powers summing to P.
  std::vector<double> ray_dx_, ray_dy_, ray_power_W_;
  mutable std::vector<std::int64_t> hit_;   // per-ray hit of the last deposit (preallocated)

  // Column hash: cells of side cell_m_ (>= capture_m_) over the particles' bounding box; particles of a
  // cell contiguous and sorted by z descending, with their coordinates copied for locality.
  std::size_t n_ = 0;
  double x0_ = 0.0, y0_ = 0.0, cell_m_ = 0.0;
  std::int64_t nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> cell_start_;   // nx*ny + 1
  std::vector<std::uint32_t> sorted_id_;
  std::vector<std::uint32_t> fill_;         // counting-sort cursor, kept to reuse its storage
  std::vector<double> sx_, sy_, sz_;
};

}  // namespace lpbf::laser
