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
//
// Absorption::fresnel (multiple reflection; nothing of it is built with constant): every hit
// deposits A(phi) of the ray's remaining power (fresnel.hpp, eps fitted so that A(0) equals
// beam.absorptivity) and reflects the ray specularly about the surface normal at the hit; a ray
// is followed until its power falls below residual_fraction of its initial power (booked as
// residual), it has hit max_hits times (residual too, counted in rays_hit_limited) or it leaves
// the particles' bounding box (missed when it never hit, reflected-out otherwise), so
//   absorbed + missed + reflected_out + residual = incident   (to round-off, per ray).
// A hit is the first capture sphere (radius p) the ray enters from outside, found by a uniform
// 3-D grid walk (Amanatides & Woo 1987) over cells of side >= 2p, each sphere binned in every
// cell its bounding box overlaps; the sphere just left is skipped. Surface normal: `sph`, the
// colour gradient -sum_b grad W_ab (Wendland C2, support 2 * normal_smoothing_m) of the
// particle hit, when it faces the ray; otherwise (and for `sphere`) the capture-sphere normal at
// the entry point. The colour gradient is computed on a particle's first hit after index() and
// cached (index() only bins the centres): a beam meets a few thousand particles, and with
// particles moving every step a gradient of every particle would cost ~90x a constant index(). The beam may be tilted by incidence_deg in the x-z plane (direction
// (sin, 0, -cos)); its axis passes through (centre, top of the capture spheres).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "solver/laser/beam.hpp"
#include "solver/laser/scan_path.hpp"

namespace lpbf::laser {

enum class Absorption { constant, fresnel };
enum class SurfaceNormal { sph, sphere };

struct RayGridOptions {
  double capture_radius_m;      // p: a ray hits a particle whose centre is within this of its axis
  double pitch_m = 0.0;         // ray spacing; 0 -> capture_radius_m / 2
  double extent_radii = 3.0;    // rays cover r <= extent_radii * w (3w keeps 1 - 1.5e-8 of P)
  Absorption absorption = Absorption::constant;
  // Absorption::fresnel only:
  double residual_fraction = 0.01;      // stop a ray below this fraction of its initial power
  int max_hits = 50;                    // stop a ray after this many hits
  SurfaceNormal normal = SurfaceNormal::sph;
  double normal_smoothing_m = 0.0;      // h of the colour gradient; 0 -> 1.3 capture_radius_m
  double incidence_deg = 0.0;           // beam tilt from the vertical, in the x-z plane, [0, 89]
};

struct DepositResult {
  double incident_W = 0.0;   // power of all rays (= P * scale)
  double absorbed_W = 0.0;   // added to q_W
  double missed_W = 0.0;     // incident power of rays that hit no particle
  std::size_t rays = 0, rays_hit = 0;
  // Absorption::fresnel only (0 with constant):
  double reflected_out_W = 0.0;   // left the particles' bounding box after >= 1 hit
  double residual_W = 0.0;        // dropped below the threshold or at the hit limit
  std::size_t hits = 0;           // hits of all rays (sum of bounce counts)
  std::size_t rays_hit_limited = 0;
  std::size_t max_hits_of_a_ray = 0;
};

class RayTracer {
 public:
  // Builds the ray template for this beam (throws lpbf::Error on non-positive sizes).
  RayTracer(const Beam& beam, const RayGridOptions& options);

  // Hash the particle centres (arrays of length n). Call again only when positions change.
  void index(const double* x_m, const double* y_m, const double* z_m, std::size_t n);
  // The same for beams centred within `margin_m` (in x and in y) of `centre` only: with constant
  // absorption every ray is vertical and hits within its capture radius, so only the particles
  // under the ray template's footprint can be hit, and the rest are left out of the hash. Deposits
  // are what index() gives there, to the bit. Fresnel rays reflect anywhere: that indexes all.
  // Moving geometry re-hashes every step: this keeps the cost to the beam's neighbourhood.
  void index_near(const double* x_m, const double* y_m, const double* z_m, std::size_t n, Point2 centre,
                  double margin_m);
  // Does the last index serve a deposit centred at `centre`?
  bool covers(Point2 centre) const;

  // ADD absorbed power [W] per particle into q_W (length n of the last index()), for a beam centred
  // at `centre` (which the last index covers()); every ray power is multiplied by `scale` (e.g. the
  // on-fraction of a step).
  DepositResult deposit(Point2 centre, double* q_W, double scale = 1.0) const;

  const Beam& beam() const { return beam_; }
  Absorption absorption() const { return absorption_; }
  double fresnel_epsilon() const { return eps_; }
  // Absorption::fresnel: the unit surface normal used for a hit on particle a entered at `entry`
  // by a ray of direction `dir` (exposed for tests).
  void surface_normal(std::size_t a, const double entry[3], const double dir[3], double n[3]) const;
  std::size_t ray_count() const { return ray_dx_.size(); }
  double pitch_m() const { return pitch_m_; }
  std::size_t indexed_particles() const { return n_; }   // in the hash (index_near: the footprint's)

 private:
  // Index of the particle ray (X, Y) hits, or -1.
  std::int64_t trace(double X, double Y) const;
  // Absorption::fresnel: the first capture sphere the ray o + t d (t > 0) enters from outside,
  // skipping particle `skip`; -1 when it leaves the grid. t of the entry in *t_hit.
  std::int64_t first_hit(const double o[3], const double d[3], std::int64_t skip, double* t_hit) const;
  void index_grid(const double* x_m, const double* y_m, const double* z_m, std::size_t n);
  // The column hash of particles ids[0..m) (all n when ids is null).
  void index_columns(const double* x_m, const double* y_m, const double* z_m, const std::uint32_t* ids, std::size_t m);
  // Absorption::fresnel, sph normals: bin the centres for the colour-gradient neighbour search.
  void index_normal_grid();
  // Unit colour-gradient normal of particle a (0 inside the material), cached on first use;
  // safe to call from concurrent rays (the value is a pure function of the indexed positions).
  void colour_normal(std::size_t a, double n[3]) const;
  DepositResult deposit_reflecting(Point2 centre, double* q_W, double scale) const;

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
  // The rays' reach from the beam centre (template radius + capture radius), and the window of
  // beam centres the hash serves: all when `window_all_`, else within window_margin_m_ of window_centre_.
  double reach_m_ = 0.0;
  bool window_all_ = true;
  Point2 window_centre_{0.0, 0.0};
  double window_margin_m_ = 0.0;
  std::vector<std::uint32_t> near_ids_;   // index_near() scratch

  // Absorption::fresnel state (empty with constant).
  Absorption absorption_;
  double eps_ = 0.0, residual_fraction_ = 0.0, smoothing_m_ = 0.0, launch_back_m_ = 0.0, z_top_m_ = 0.0;
  int max_hits_ = 0;
  SurfaceNormal normal_mode_ = SurfaceNormal::sph;
  double dir_[3] = {0.0, 0.0, -1.0}, e1_[3] = {1.0, 0.0, 0.0};   // beam direction, template x axis
  double g0_[3] = {0.0, 0.0, 0.0}, g_cell_m_ = 0.0, g_hi_[3] = {0.0, 0.0, 0.0};
  std::int64_t gn_[3] = {0, 0, 0};
  std::vector<std::uint32_t> g_start_, g_item_;   // cell -> particles whose sphere box overlaps it
  // index() scratch: particles sorted by the cell of their sphere box's low corner.
  std::vector<std::uint32_t> base_key_, base_start_, base_item_;
  std::vector<std::uint8_t> base_span_;
  std::vector<double> px_, py_, pz_;               // particle centres (input order)
  // Centre-binned grid of cells >= the kernel support for the colour gradient's neighbours.
  double nb_lo_[3] = {0.0, 0.0, 0.0}, nb_cell_m_ = 0.0;
  std::int64_t nb_m_[3] = {0, 0, 0};
  std::vector<std::uint32_t> nb_start_, nb_item_, nb_key_;
  // The normals grid's cell along axis k of coordinate v (clamped to the grid).
  std::int64_t nb_cell(double v, int k) const {
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((v - nb_lo_[k]) / nb_cell_m_)), 0, nb_m_[k] - 1);
  }
  // Colour-gradient unit normals (0: none) and their cache state: 0 not computed, 1 being
  // written, 2 valid (accessed through std::atomic_ref by the parallel rays).
  mutable std::vector<double> nx_c_, ny_c_, nz_c_;
  mutable std::vector<std::uint8_t> normal_state_;
  // Per-ray hit slots (max_hits each) filled in parallel, summed serially in ray order.
  mutable std::vector<std::uint32_t> slot_id_;
  mutable std::vector<double> slot_W_;
  mutable std::vector<std::uint16_t> slot_count_;
  mutable std::vector<double> ray_end_W_;          // power left when the ray stopped
  mutable std::vector<std::uint8_t> ray_end_;      // 0 missed, 1 reflected out, 2 residual, 3 hit limit
};

}  // namespace lpbf::laser
