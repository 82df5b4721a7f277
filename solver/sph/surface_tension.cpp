#include "solver/sph/surface_tension.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <nlohmann/json.hpp>

#include "solver/base/parallel.hpp"
#include "solver/sph/capillary_balance.hpp"

namespace lpbf::sph {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// Solves M g = r for a symmetric 3x3 M (m = xx, xy, xz, yy, yz, zz); false when M is singular
// to working accuracy (a row with too few neighbours to span three directions).
bool solve_sym3(const double m[6], const double r[3], double g[3]) {
  const double a = m[0], b = m[1], c = m[2], d = m[3], e = m[4], f = m[5];
  const double c00 = d * f - e * e, c01 = c * e - b * f, c02 = b * e - c * d;
  const double det = a * c00 + b * c01 + c * c02;
  const double scale = std::abs(a * d * f) + 1e-300;
  if (!(std::abs(det) > 1e-8 * scale)) return false;
  const double c11 = a * f - c * c, c12 = b * c - a * e, c22 = a * d - b * b;
  g[0] = (c00 * r[0] + c01 * r[1] + c02 * r[2]) / det;
  g[1] = (c01 * r[0] + c11 * r[1] + c12 * r[2]) / det;
  g[2] = (c02 * r[0] + c12 * r[1] + c22 * r[2]) / det;
  return true;
}

// An orthonormal pair spanning the plane normal to the unit vector n.
void tangent_basis(double nx, double ny, double nz, double t1[3], double t2[3]) {
  // Cross n with the coordinate axis least aligned with it.
  const double ax = std::abs(nx), ay = std::abs(ny), az = std::abs(nz);
  double e[3] = {0.0, 0.0, 0.0};
  e[ax <= ay && ax <= az ? 0 : (ay <= az ? 1 : 2)] = 1.0;
  t1[0] = ny * e[2] - nz * e[1], t1[1] = nz * e[0] - nx * e[2], t1[2] = nx * e[1] - ny * e[0];
  const double l = std::sqrt(t1[0] * t1[0] + t1[1] * t1[1] + t1[2] * t1[2]);
  t1[0] /= l, t1[1] /= l, t1[2] /= l;
  t2[0] = ny * t1[2] - nz * t1[1], t2[1] = nz * t1[0] - nx * t1[2], t2[2] = nx * t1[1] - ny * t1[0];
}

// The principal curvatures at a surface row's own level from the tangential sums of forces_impl (VF < 0
// weights): the curvature tensor C = -N M^-1 (convex positive), its principal curvatures g_i,
// each taken back from the mean level of the neighbours to a's.
//   The normal's variation across a pair measures the curvature of the level surface the
// neighbour sits on: g = k / (1 - d k) along each principal direction for a neighbour d deeper
// than a's level (its tangential offset shrinks by 1 - d k while its normal turns as at a's
// level). Back to a's level: k = g / (1 + d g), with d the mean level depth of the weights
// w = VF |r_t|^2: the depth below a's tangent plane less the drop of a's own curved level,
// r_t C r_t / 2 (a neighbour on a's level lies that far below the plane; counting it as depth
// took 2 % off a column's curvature). d is held within +-h/2: on a resolved surface the
// neighbours' mean level depth is a small part of h (0.001 h on the packed shapes of the tests),
// and beyond that C is noise whose drop term sets d (unheld, a 400 W keyhole through a powder
// bed reached v_max 119 m/s).
//   Where the neighbours do not span the plane (the smaller eigenvalue of M below
// kTangentIsotropyLow of the larger: a filament, an edge, a lone pair) M^-1 would amplify the
// normals' noise along the direction it lacks, and C = (tr N / tr M) I, the isotropic form,
// is taken instead; above kTangentIsotropyHigh the corrected C, in between a linear blend.
struct PrincipalCurvatures {
  double k1 = 0.0, k2 = 0.0;
};
PrincipalCurvatures level_curvature(const double N[4], const double M[3], const double Q[3], double depth, double h_m) {
  const double trM = M[0] + M[2], detM = M[0] * M[2] - M[1] * M[1];
  if (!(trM < 0.0)) return {};
  const double disc_M = std::sqrt(0.25 * (M[0] - M[2]) * (M[0] - M[2]) + M[1] * M[1]);
  const double lo = 0.5 * trM + disc_M, hi = 0.5 * trM - disc_M;   // both <= 0: |lo| <= |hi|
  // Blended by the eigenvalue ratio of M between the isotropic form and the corrected one, so
  // that kappa does not jump as a row's neighbourhood crosses a threshold.
  const double ratio = lo / hi;
  const double f = std::clamp((ratio - kTangentIsotropyLow) / (kTangentIsotropyHigh - kTangentIsotropyLow), 0.0, 1.0);
  const double iso = -(N[0] + N[3]) / trM;
  double C00 = iso, C01 = 0.0, C11 = iso;
  if (f > 0.0) {
    const double i00 = M[2] / detM, i01 = -M[1] / detM, i11 = M[0] / detM;
    C00 = f * -(N[0] * i00 + N[1] * i01) + (1.0 - f) * iso;
    C11 = f * -(N[2] * i01 + N[3] * i11) + (1.0 - f) * iso;
    C01 = f * -0.5 * (N[0] * i01 + N[1] * i11 + N[2] * i00 + N[3] * i01);   // the symmetric part
  }
  const double den = trM;   // sum of w = VF |r_t|^2
  const double d = std::clamp((depth - 0.5 * (C00 * Q[0] + 2.0 * C01 * Q[1] + C11 * Q[2])) / den, -0.5 * h_m, 0.5 * h_m);
  const double mean = 0.5 * (C00 + C11), disc = std::sqrt(0.25 * (C00 - C11) * (C00 - C11) + C01 * C01);
  const double g1 = mean + disc, g2 = mean - disc;
  return {g1 / std::max(1.0 + d * g1, 0.5), g2 / std::max(1.0 + d * g2, 0.5)};
}

// The surface normals with a static contact angle (surface_tension.hpp). Which rows are on the
// free surface is decided by the metal's colour as without wetting (the liquid-solid interface
// of a droplet's footprint is not a free surface); their normal comes from the liquid-only
// colour gradient g_L = g - g_S, which does not see the solid as liquid.
template <class Kernel>
void wetting_normals(const SurfaceTensionLaw& law, const FlowConstants& c, const Periodicity& per,
                     const neighbors::PairList& pl, const FlowBlock& b, CapillaryRows& o) {
  const std::size_t nf = b.n_fluid;
  const double h = c.h_m, S2 = c.support_m() * c.support_m(), reliable = kReliableNormal / h;
  const double theta = *law.contact_angle_deg * std::numbers::pi / 180.0, cos_t = std::cos(theta), sin_t = std::sin(theta);
  const double* x = b.x.data();
  const double* y = b.y.data();
  const double* z = b.z.data();
  const std::size_t* rs = pl.row_start.data();
  const std::uint32_t* col = pl.col.data();
  // Wall normal, distance to the wall and blend factor. f = (d_w - p) / h (Meier et al. 2021):
  // the first layer over a wall (d_w = p) carries the contact angle alone, the correction fades
  // out over one smoothing length above it.
#pragma omp parallel for schedule(dynamic, 128) if (nf >= kParallelMin / 4)
  for (std::size_t a = 0; a < nf; ++a) {
    const double g = std::sqrt(o.gx[a] * o.gx[a] + o.gy[a] * o.gy[a] + o.gz[a] * o.gz[a]);
    o.surface[a] = g > reliable && o.shepard[a] < kSurfaceShepard;
    o.lx[a] = o.gx[a] - o.wx[a];
    o.ly[a] = o.gy[a] - o.wy[a];
    o.lz[a] = o.gz[a] - o.wz[a];
    o.wall_blend[a] = 1.0;
    const double gw = std::sqrt(o.wx[a] * o.wx[a] + o.wy[a] * o.wy[a] + o.wz[a] * o.wz[a]);
    if (!o.surface[a] || !(gw > 0.0)) continue;
    const double nwx = -o.wx[a] / gw, nwy = -o.wy[a] / gw, nwz = -o.wz[a] / gw;
    o.wx[a] = nwx, o.wy[a] = nwy, o.wz[a] = nwz;
    double d_w = kInf;
    for (std::size_t j = rs[a]; j < rs[a + 1]; ++j) {
      const std::uint32_t q = col[j];
      if (q < nf) continue;
      const auto [dx, dy, dz, r2] = pair_offset(per, x, y, z, a, q);
      if (r2 < S2) d_w = std::min(d_w, dx * nwx + dy * nwy + dz * nwz);
    }
    const double spacing = std::cbrt(b.mass[a] / c.rho0_kg_per_m3);
    o.wall_blend[a] = std::clamp((d_w - spacing) / h, 0.0, 1.0);
  }
  // Near a wall g_L is spoiled by the solid side it does not see (it tilts out of the wall): it
  // is extrapolated from the surface rows beyond the wall's reach, n~ from f_a g_L,a + (1 - f_a)
  // <g_L>, <g_L> = sum_b V_b W_ab g_L,b / sum_b V_b W_ab over the surface rows b with f_b = 1
  // (Meier et al. 2021 weight b by f_b, which takes in the second layer's spoiled g_L at
  // f = 0.77: on the sessile droplet of the tests that left the cap's angle 5-8 deg high),
  // then turned.
#pragma omp parallel for schedule(dynamic, 128) if (nf >= kParallelMin / 4)
  for (std::size_t a = 0; a < nf; ++a) {
    o.nx[a] = o.ny[a] = o.nz[a] = 0.0;
    if (!o.surface[a]) continue;
    const double f = o.wall_blend[a];
    double ex = o.lx[a], ey = o.ly[a], ez = o.lz[a];
    if (f < 1.0) {
      double sw = 0.0, sx = 0.0, sy = 0.0, sz = 0.0;
      for (std::size_t j = rs[a]; j < rs[a + 1]; ++j) {
        const std::uint32_t q = col[j];
        if (q >= nf || !o.surface[q] || o.wall_blend[q] < 1.0) continue;
        const double r2 = pair_offset(per, x, y, z, a, q).r2;
        if (r2 >= S2) continue;
        const double w = b.mass[q] / b.rho[q] * Kernel::W(std::sqrt(r2), h);
        sw += w;
        sx += w * o.lx[q];
        sy += w * o.ly[q];
        sz += w * o.lz[q];
      }
      if (sw > 0.0) {
        ex = f * ex + (1.0 - f) * sx / sw;
        ey = f * ey + (1.0 - f) * sy / sw;
        ez = f * ez + (1.0 - f) * sz / sw;
      }
    }
    const double e = std::sqrt(ex * ex + ey * ey + ez * ez);
    if (!(e > 0.0)) continue;
    ex /= e, ey /= e, ez /= e;
    if (f < 1.0) {
      // Inward normal at the contact line: -n_w cos theta + t_w sin theta, t_w pointing along the
      // wall into the liquid (theta = 90 deg: along the wall; 0: into the wall, a spreading film;
      // 180: out of it). A normal along n_w has no contact-line direction and is kept.
      const double nwx = o.wx[a], nwy = o.wy[a], nwz = o.wz[a], en = ex * nwx + ey * nwy + ez * nwz;
      double tx = ex - en * nwx, ty = ey - en * nwy, tz = ez - en * nwz;
      const double t = std::sqrt(tx * tx + ty * ty + tz * tz);
      if (t > 1e-6) {
        tx /= t, ty /= t, tz /= t;
        ex = f * ex + (1.0 - f) * (sin_t * tx - cos_t * nwx);
        ey = f * ey + (1.0 - f) * (sin_t * ty - cos_t * nwy);
        ez = f * ez + (1.0 - f) * (sin_t * tz - cos_t * nwz);
        const double m = std::sqrt(ex * ex + ey * ey + ez * ez);
        if (!(m > 0.0)) continue;
        ex /= m, ey /= m, ez /= m;
      }
    }
    o.nx[a] = ex;
    o.ny[a] = ey;
    o.nz[a] = ez;
  }
}

template <class Kernel>
CapillaryTotals forces_impl(const SurfaceTensionLaw& law, const FlowConstants& c, const Periodicity& per,
                            const neighbors::PairList& pl, const FlowBlock& b, const double* T, double delta_integral,
                            CapillaryRows& o) {
  const std::size_t nf = b.n_fluid;
  const double h = c.h_m, S2 = c.support_m() * c.support_m(), reliable = kReliableNormal / h, kappa_cap = 2.0 / h;
  const double* x = b.x.data();
  const double* y = b.y.data();
  const double* z = b.z.data();
  const std::size_t* rs = pl.row_start.data();
  const std::uint32_t* col = pl.col.data();
  // Shepard sum c_a = sum_b V_b W_ab (self included) of the metal: ~1 inside however the
  // particles are arranged, 0.79 on a flat lattice surface's top layer (less on convex edges).
  // In a disordered interior grad c is not zero (sum_b V_b grad W_ab of an irregular packing),
  // and a row there would take a normal of noise and a curvature at the cap.
  const double W0 = Kernel::W(0.0, h);
  const bool wetting = law.contact_angle_deg.has_value();
#pragma omp parallel for schedule(dynamic, 128) if (nf >= kParallelMin / 4)
  for (std::size_t a = 0; a < nf; ++a) {
    double sum = b.mass[a] / b.rho[a] * W0, sx = 0.0, sy = 0.0, sz = 0.0;
    for (std::size_t j = rs[a]; j < rs[a + 1]; ++j) {
      const std::uint32_t q = col[j];
      const auto [dx, dy, dz, r2] = pair_offset(per, x, y, z, a, q);
      if (r2 >= S2) continue;
      const double r = std::sqrt(r2), V = b.mass[q] / b.rho[q];
      sum += V * Kernel::W(r, h);
      if (wetting && q >= nf && r2 > 0.0) {
        const double F = V * Kernel::dWdr(r, h) / r;
        sx += F * dx;
        sy += F * dy;
        sz += F * dz;
      }
    }
    o.shepard[a] = sum;
    if (wetting) {
      o.wx[a] = c.gradient_scale * sx;
      o.wy[a] = c.gradient_scale * sy;
      o.wz[a] = c.gradient_scale * sz;
    }
  }
  if (wetting) {
    wetting_normals<Kernel>(law, c, per, pl, b, o);
  } else {
    for (std::size_t a = 0; a < nf; ++a) {
      const double g = std::sqrt(o.gx[a] * o.gx[a] + o.gy[a] * o.gy[a] + o.gz[a] * o.gz[a]);
      const bool ok = g > reliable && o.shepard[a] < kSurfaceShepard;
      o.nx[a] = ok ? o.gx[a] / g : 0.0;
      o.ny[a] = ok ? o.gy[a] / g : 0.0;
      o.nz[a] = ok ? o.gz[a] / g : 0.0;
    }
  }
  const double dsdT = law.dsigma_dT_N_per_m_K;
#pragma omp parallel for schedule(dynamic, 128) if (nf >= kParallelMin / 4)
  for (std::size_t a = 0; a < nf; ++a) {
    o.kappa_per_m[a] = o.kappa_surface_per_m[a] = o.fx_N[a] = o.fy_N[a] = o.fz_N[a] = 0.0;
    o.capped[a] = 0;
    const double nxa = o.nx[a], nya = o.ny[a], nza = o.nz[a];
    if (nxa == 0.0 && nya == 0.0 && nza == 0.0) continue;
    // Curvature: the surface gradient of n from the surface neighbours in a's tangent plane
    // (t1, t2), with the kernel-gradient correction (Bonet & Lok 1999) in that plane:
    // C = -N M^-1, N_ij = sum_b VF (n_a - n_b).t_i (r_ab.t_j), M_ij = sum_b VF (r_ab.t_i)
    // (r_ab.t_j). Exact for a linear normal field on any neighbourhood that spans the plane,
    // however anisotropic. Normalising by the trace of M instead (the isotropic form, as Adami,
    // Hu & Adams 2010's reproducing divergence does) is exact only where the neighbours are
    // spread alike along both directions; the spacing of a surface
    // that deforms is not (a column's linear mode stretches its top layer around and squeezes it
    // along the axis), and that made the curvature's response to the column's radius 1.3 x
    // Laplace's.
    double t1[3], t2[3];
    tangent_basis(nxa, nya, nza, t1, t2);
    double N[4] = {0.0, 0.0, 0.0, 0.0}, M[3] = {0.0, 0.0, 0.0}, Q[3] = {0.0, 0.0, 0.0}, depth = 0.0;
    // Temperature gradient with the first-order correction (M^-1), exact for a linear field
    // on the truncated support of a surface row.
    double m[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, gT[3] = {0.0, 0.0, 0.0};
    const double Ta = T[a];
    for (std::size_t j = rs[a]; j < rs[a + 1]; ++j) {
      const std::uint32_t q = col[j];
      const auto [dx, dy, dz, r2] = pair_offset(per, x, y, z, a, q);
      if (r2 >= S2 || r2 <= 0.0) continue;
      const double r = std::sqrt(r2);
      const double VF = b.mass[q] / b.rho[q] * Kernel::dWdr(r, h) / r;
      m[0] += VF * dx * dx;
      m[1] += VF * dx * dy;
      m[2] += VF * dx * dz;
      m[3] += VF * dy * dy;
      m[4] += VF * dy * dz;
      m[5] += VF * dz * dz;
      const double dT = T[q] - Ta;
      gT[0] += VF * dT * dx;
      gT[1] += VF * dT * dy;
      gT[2] += VF * dT * dz;
      if (q >= nf || (o.nx[q] == 0.0 && o.ny[q] == 0.0 && o.nz[q] == 0.0)) continue;
      const double dnx = nxa - o.nx[q], dny = nya - o.ny[q], dnz = nza - o.nz[q];
      const double r1 = dx * t1[0] + dy * t1[1] + dz * t1[2], r2t = dx * t2[0] + dy * t2[1] + dz * t2[2];
      const double n1 = dnx * t1[0] + dny * t1[1] + dnz * t1[2], n2 = dnx * t2[0] + dny * t2[1] + dnz * t2[2];
      N[0] += VF * n1 * r1, N[1] += VF * n1 * r2t, N[2] += VF * n2 * r1, N[3] += VF * n2 * r2t;
      M[0] += VF * r1 * r1, M[1] += VF * r1 * r2t, M[2] += VF * r2t * r2t;
      const double w = VF * (r1 * r1 + r2t * r2t), rn = dx * nxa + dy * nya + dz * nza;
      depth -= w * rn;   // b lies -rn below a's tangent plane along the inward normal
      Q[0] += w * r1 * r1, Q[1] += w * r1 * r2t, Q[2] += w * r2t * r2t;
    }
    // A surface curved more tightly than a sphere of radius h is below the kernel's resolution
    // (a lone particle or a one-particle filament: the curvature reached 1 / (0.3 um) at
    // p = 10 um and drove the density error to 11 %): held at 2 / h and counted.
    const auto [k1, k2] = level_curvature(N, M, Q, depth, h);
    const double k_level = k1 + k2, kappa = std::clamp(k_level, -kappa_cap, kappa_cap);
    o.capped[a] = kappa != k_level;
    // The free surface lies half a spacing out of the top row's centres (the row's volume
    // p^3 reaches p/2 beyond them): its level surface, k_i / (1 + k_i p / 2), carries the
    // capillary pressure (2 / R on a packed sphere whose top shell sits at R - p/2).
    const double half_p = 0.5 * std::cbrt(b.mass[a] / c.rho0_kg_per_m3);
    const double k_surface = k1 / std::max(1.0 + half_p * k1, 0.5) + k2 / std::max(1.0 + half_p * k2, 0.5);
    o.kappa_surface_per_m[a] = std::clamp(k_surface, -kappa_cap, kappa_cap);
    double G[3] = {0.0, 0.0, 0.0};
    const double mneg[6] = {-m[0], -m[1], -m[2], -m[3], -m[4], -m[5]};
    if (dsdT != 0.0 && !solve_sym3(mneg, gT, G)) G[0] = G[1] = G[2] = 0.0;
    const double Gn = G[0] * nxa + G[1] * nya + G[2] * nza;
    const double g = std::sqrt(o.gx[a] * o.gx[a] + o.gy[a] * o.gy[a] + o.gz[a] * o.gz[a]);
    const double Vd = b.mass[a] / b.rho[a] * g / delta_integral;   // V_a delta_a [m^2]
    const double sk = law.sigma_N_per_m(Ta) * kappa;
    o.kappa_per_m[a] = kappa;
    o.fx_N[a] = Vd * (sk * nxa + dsdT * (G[0] - Gn * nxa));
    o.fy_N[a] = Vd * (sk * nya + dsdT * (G[1] - Gn * nya));
    o.fz_N[a] = Vd * (sk * nza + dsdT * (G[2] - Gn * nza));
  }
  CapillaryTotals t;
  for (std::size_t a = 0; a < nf; ++a) {
    if (o.nx[a] == 0.0 && o.ny[a] == 0.0 && o.nz[a] == 0.0) continue;
    ++t.surface;
    t.capped += o.capped[a];
    if (wetting) t.contact += o.wall_blend[a] < 1.0;
    t.force_N[0] += o.fx_N[a];
    t.force_N[1] += o.fy_N[a];
    t.force_N[2] += o.fz_N[a];
    t.force_abs_N += std::sqrt(o.fx_N[a] * o.fx_N[a] + o.fy_N[a] * o.fy_N[a] + o.fz_N[a] * o.fz_N[a]);
    t.sigma_max_N_per_m = std::max(t.sigma_max_N_per_m, law.sigma_N_per_m(T[a]));
    t.kappa_max_per_m = std::max(t.kappa_max_per_m, std::abs(o.kappa_per_m[a]));
  }
  return t;
}
}  // namespace

SurfaceTensionLaw SurfaceTensionLaw::from_scene(const nlohmann::json& scene) {
  const auto& st = scene.at("surface_tension");
  SurfaceTensionLaw l;
  l.sigma0_N_per_m = st.at("sigma_N_per_m").get<double>();
  l.dsigma_dT_N_per_m_K = st.at("dsigma_dT_N_per_m_K").get<double>();
  l.reference_K = st.at("reference_K").get<double>();
  if (const auto& th = st.at("contact_angle_deg"); !th.is_null()) l.contact_angle_deg = th.get<double>();
  return l;
}

double flat_surface_delta_integral(KernelKind kernel, double h_over_p, double gradient_scale) {
  // Particles at integer lattice points with z <= 0, spacing 1; |grad c| of layer -k is along z.
  const int reach = static_cast<int>(std::ceil(kKernelSupport * h_over_p));
  double sum = 0.0;
  for (int k = 0; k <= reach; ++k) {
    double gz = 0.0;
    for (int i = -reach; i <= reach; ++i)
      for (int j = -reach; j <= reach; ++j)
        for (int l = -reach; l <= reach; ++l) {
          if (-k + l > 0) continue;   // neighbour above the surface: none
          const double r = std::sqrt(double(i * i + j * j + l * l));
          if (r > 0.0) gz += kernel_dWdr(kernel, r, h_over_p) / r * double(-l);   // r_ab,z = -l
        }
    const double g = std::abs(gradient_scale * gz);
    if (g * h_over_p > kReliableNormal) sum += g;
  }
  return sum;
}

double capillary_dt_s(const FlowConstants& c, double sigma) {
  if (!(sigma > 0.0)) return kInf;
  const double h = c.h_m;
  return kCapillaryCourant * std::sqrt(c.rho0_kg_per_m3 * h * h * h / (2.0 * std::numbers::pi * sigma));
}

CapillaryTotals capillary_forces(const SurfaceTensionLaw& law, const FlowConstants& c, const Periodicity& per,
                                 const neighbors::PairList& pairs, const FlowBlock& b, const double* T_K_row,
                                 double delta_integral, CapillaryRows& o) {
  const std::size_t nf = b.n_fluid;
  for (auto* v : {&o.gx, &o.gy, &o.gz, &o.shepard, &o.nx, &o.ny, &o.nz, &o.kappa_per_m, &o.kappa_surface_per_m, &o.fx_N, &o.fy_N, &o.fz_N}) v->resize(nf);
  o.capped.resize(nf);
  if (law.contact_angle_deg) {
    for (auto* v : {&o.wx, &o.wy, &o.wz, &o.lx, &o.ly, &o.lz, &o.wall_blend}) v->resize(nf);
    o.surface.resize(nf);
  }
  if (nf == 0) return {};
  colour_gradient(c, per, pairs, b, o.gx.data(), o.gy.data(), o.gz.data());
  if (c.kernel == KernelKind::wendland_c2)
    return forces_impl<WendlandC2>(law, c, per, pairs, b, T_K_row, delta_integral, o);
  return forces_impl<CubicSpline>(law, c, per, pairs, b, T_K_row, delta_integral, o);
}

SurfaceTensionModule::SurfaceTensionModule(core::SimulationState& s)
    : law_(SurfaceTensionLaw::from_scene(s.scene)), dt_bound_s_(kInf) {
  const auto& cfg = s.config;
  const double sG = cfg.laplacian_correction ? 1.0 / lattice_gradient_moment(cfg.kernel, cfg.smoothing_ratio) : 1.0;
  delta_integral_ = flat_surface_delta_integral(cfg.kernel, cfg.smoothing_ratio, sG);
  s.published.set<FlowForces>(this);
  const auto& st = s.scene.at("surface_tension");
  balanced_ = st.at("balanced_force").get<bool>();
  if (st.at("particle_shifting").get<bool>()) {
    shifting_ = std::make_unique<ParticleShifting>();
    s.published.set<ParticleShifting>(shifting_.get());
  }
}

void SurfaceTensionModule::add_accelerations(const core::SimulationState& s, FlowRegion& region) {
  auto& b = region.block;
  const auto& p = s.particles;
  T_row_.resize(b.n);
  for (std::size_t r = 0; r < b.n; ++r) T_row_[r] = p.T_K[region.global[r]];
  const CapillaryTotals t =
      capillary_forces(law_, region.constants, region.periodicity, region.pairs, b, T_row_.data(), delta_integral_, rows_);
  if (balanced_)
    balance_capillary_forces(law_, region.constants, region.periodicity, region.pairs, b, T_row_.data(), delta_integral_,
                             rows_, kappa_balanced_);
  for (std::size_t a = 0; a < b.n_fluid; ++a) {
    const double m = b.mass[a];
    b.ext_ax[a] += rows_.fx_N[a] / m;
    b.ext_ay[a] += rows_.fy_N[a] / m;
    b.ext_az[a] += rows_.fz_N[a] / m;
  }
  dt_bound_s_ = capillary_dt_s(region.constants, t.sigma_max_N_per_m);
  ++evaluations_;
  sigma_max_seen_ = std::max(sigma_max_seen_, t.sigma_max_N_per_m);
  kappa_max_seen_ = std::max(kappa_max_seen_, t.kappa_max_per_m);
  max_surface_ = std::max(max_surface_, t.surface);
  max_contact_ = std::max(max_contact_, t.contact);
  capped_ += t.capped;
}

void SurfaceTensionModule::count_sub_step(bool limited) {
  if (sub_steps_ == 0 || dt_bound_s_ < dt_min_s_) dt_min_s_ = dt_bound_s_;
  ++sub_steps_;
  limited_sub_steps_ += limited;
}

nlohmann::json SurfaceTensionModule::report() const {
  nlohmann::json r = {{"evaluations", evaluations_},
          {"sub_steps", sub_steps_},
          {"capillary_limited_sub_steps", limited_sub_steps_},
          {"capillary_bound_min_s", dt_min_s_},
          {"max_sigma_N_per_m", sigma_max_seen_},
          {"max_curvature_per_m", kappa_max_seen_},
          {"max_surface_particles", max_surface_},
          {"curvature_capped_evaluations", capped_},
          {"flat_surface_delta_integral", delta_integral_},
          {"sigma_N_per_m", law_.sigma0_N_per_m},
          {"dsigma_dT_N_per_m_K", law_.dsigma_dT_N_per_m_K},
          {"reference_K", law_.reference_K},
          {"contact_angle_deg", law_.contact_angle_deg ? nlohmann::json(*law_.contact_angle_deg) : nlohmann::json()},
          {"max_contact_line_particles", max_contact_},
          {"balanced_force", balanced_}};
  if (shifting_) r["particle_shifting"] = shifting_->report();
  return r;
}

std::unique_ptr<core::Module> make_surface_tension(core::SimulationState& s) {
  return std::make_unique<SurfaceTensionModule>(s);
}

core::ModuleSpec surface_tension_module() {
  core::ModuleSpec m{"surface_tension",
                     "continuum surface force and Marangoni shear on the melt's free surface (at the flow rate)",
                     {core::Field::temperature},
                     {"melt_flow"},
                     true,
                     "",
                     false,
                     &make_surface_tension};
  using K = core::KeyType;
  m.parameters = {
      {"kinetics.rate_smoothing_K",
       {
          {"surface_tension.sigma_N_per_m", K::Number, 1.389, 0.0, 100.0, false, {}, 0, "surface tension at surface_tension.reference_K (Schneider et al. 2002, Ti-6Al-4V) [N/m]"},
          {"surface_tension.dsigma_dT_N_per_m_K", K::Number, -9.017e-4, -1.0, 1.0, false, {}, 0, "temperature coefficient of the surface tension, drives Marangoni flow (Schneider et al. 2002) [N/(m K)]"},
          {"surface_tension.reference_K", K::Number, 1933.15, 0.0, 1e5, true, {}, 0, "reference temperature of surface_tension.sigma_N_per_m (1660 C, Schneider et al. 2002) [K]"},
          {"surface_tension.contact_angle_deg", K::Number, nullptr, 0.0, 180.0, false, {}, 0, "static contact angle of the melt on walls (plate, grains), through the liquid; unset: the solid counts as metal, complete wetting of the melt's own solid [deg]"},
       }},
  };
  m.parameters.push_back(interface_stabilisation_keys());
  return m;
}

}  // namespace lpbf::sph
