// SPH heat conduction against analytic solutions (physics.md 2.5, 7, 11.2, 11.3) and its
// conservation property (2.1).
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include <gtest/gtest.h>

#include "solver/base/parallel.hpp"
#include "tests/solver/sph/thermal_rig.hpp"

using lpbf::core::MaterialSpec;
using lpbf::test::ThermalRig;
namespace flag = lpbf::core::flag;

namespace {
constexpr double kP = 5e-6;

// Semi-infinite column along -z below z = 0, `lateral` x `lateral` cells periodic in x, y,
// with three Dirichlet layers at T_top above z = 0. A Dirichlet value lives where its particles
// are: the boundary surface of the discrete problem is the first fixed layer, z_s = p / 2
// (nodes carry values, as in finite differences), so depths are measured from there.
constexpr double kSurface = 0.5 * kP;
void semi_infinite_column(ThermalRig& rig, std::size_t depth_cells, std::size_t lateral, double T0, double T_top) {
  const double L = lateral * kP;
  rig.add_block({0, 0, -double(depth_cells) * kP}, {lateral, lateral, depth_cells});
  const std::size_t first_fixed = rig.s.n;
  rig.add_block({0, 0, 0}, {lateral, lateral, 3}, flag::fixed_T);
  rig.finalise(T0, true, {0, 0}, {L, L});
  for (std::size_t i = first_fixed; i < rig.s.n; ++i) rig.set_T(i, T_top);
}
}  // namespace

TEST(Conduction, SemiInfiniteStepMatchesErfcProfileAndFlux) {
  // physics.md 7 / 11.2: surface held at T_s from t = 0, body at T_ref:
  //   T = T_ref + (T_s - T_ref) erfc(x / (2 sqrt(alpha t))),  q_s = k (T_s - T_ref) / sqrt(pi alpha t).
  const double k = 25.0, rho = 4000.0, c = 700.0, alpha = k / (rho * c);
  ThermalRig rig(MaterialSpec::constant(k, rho, c, 0.0, 1878.0, 1933.0), false, kP);
  const double T0 = 300.0, Ts = 1300.0, dT = Ts - T0;
  const std::size_t lateral = 8;
  semi_infinite_column(rig, 60, lateral, T0, Ts);
  const double area = std::pow(lateral * kP, 2);
  const double dt = rig.stable_dt(T0);
  const double t_end = std::pow(10.0 * kP, 2) / alpha;   // diffusion length 2 sqrt(alpha t) = 20 p
  const auto steps = static_cast<std::size_t>(std::ceil(t_end / dt));
  const double E0 = rig.stored_J(flag::fixed_T);
  double E_prev = E0;
  double flux_sim = 0.0;
  for (std::size_t n = 0; n < steps; ++n) {
    rig.step(dt);
    const double E = rig.stored_J(flag::fixed_T);
    flux_sim = (E - E_prev) / dt / area;   // flux into the body over the last step
    E_prev = E;
  }
  const double t = rig.t_s;
  double max_err = 0.0;
  for (std::size_t i = 0; i < rig.s.n; ++i) {
    if (rig.s.flags[i] & flag::fixed_T) continue;
    const double depth = kSurface - rig.s.z_m[i];
    const double exact = T0 + dT * std::erfc(depth / (2.0 * std::sqrt(alpha * t)));
    max_err = std::max(max_err, std::abs(rig.s.T_K[i] - exact));
  }
  RecordProperty("profile_max_err_over_dT", std::to_string(max_err / dT));
  EXPECT_LT(max_err, 0.01 * dT) << "profile";
  // Energy in z < 0: rho c dT A int_{z_s}^inf erfc(u / l) du, l = 2 sqrt(alpha t), with
  // int_0^d erfc(u/l) du = d erfc(d/l) + l (1 - exp(-d^2/l^2)) / sqrt(pi).
  const double l = 2.0 * std::sqrt(alpha * t), d = kSurface;
  const double Q_exact =
      rho * c * dT * area * (l / std::sqrt(M_PI) - d * std::erfc(d / l) - l * (1.0 - std::exp(-d * d / (l * l))) / std::sqrt(M_PI));
  RecordProperty("energy_ratio", std::to_string((E_prev - E0) / Q_exact));
  EXPECT_NEAR((E_prev - E0) / Q_exact, 1.0, 0.02) << "absorbed energy";
  // Flux through z = 0 at the middle of the last step (explicit Euler: the step's mean).
  const double tm = t - 0.5 * dt;
  const double q_exact = k * dT / std::sqrt(M_PI * alpha * tm) * std::exp(-d * d / (4.0 * alpha * tm));
  RecordProperty("flux_ratio", std::to_string(flux_sim / q_exact));
  EXPECT_NEAR(flux_sim / q_exact, 1.0, 0.03) << "surface flux";
}

TEST(Conduction, ClosedBoxConservesEnthalpyToRoundOff) {
  // Temperature-dependent Ti-6Al-4V with latent heat, random temperatures across the melting range.
  ThermalRig rig(MaterialSpec{}, true, kP);
  rig.add_block({0, 0, 0}, {12, 12, 12});
  rig.finalise(300.0);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(300.0, 2800.0);
  for (std::size_t i = 0; i < rig.s.n; ++i) rig.set_T(i, U(rng));
  const double E0 = rig.stored_J();
  double moved = 0.0;   // energy that changed hands, for scale
  const double dt = 0.1 * rig.mat.min_rhoc_over_k(300.0, 3000.0) * rig.g.h_m * rig.g.h_m;
  for (int n = 0; n < 300; ++n) {
    const std::vector<double> H0 = rig.s.H_J_per_kg;
    rig.step(dt);
    for (std::size_t i = 0; i < rig.s.n; ++i) moved += rig.s.mass_kg[i] * std::abs(rig.s.H_J_per_kg[i] - H0[i]);
  }
  const double E = rig.stored_J();
  EXPECT_LT(std::abs(E - E0), 1e-12 * std::abs(E0));
  EXPECT_LT(std::abs(E - E0), 1e-12 * moved);
  EXPECT_GT(moved, 1e-3 * E0);   // heat did flow
}

TEST(Conduction, MovingPathMatchesFrozenPath) {
  // The Verlet-list path recomputes w_ab from positions each step; on a static jittered body it
  // must reproduce the frozen CSR path up to the float rounding of stored weights (~1e-7).
  auto make = [](ThermalRig& rig) {
    rig.add_block({0, 0, 0}, {10, 10, 10});
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> J(-0.1 * kP, 0.1 * kP);
    for (std::size_t i = 0; i < rig.s.n; ++i) {
      rig.s.x_m[i] += J(rng);
      rig.s.y_m[i] += J(rng);
      rig.s.z_m[i] += J(rng);
    }
    rig.finalise(300.0);
    for (std::size_t i = 0; i < rig.s.n; ++i)
      if (rig.s.z_m[i] > 7 * kP) rig.set_T(i, 2200.0);
  };
  ThermalRig frozen(MaterialSpec{}, true, kP), moving(MaterialSpec{}, true, kP);
  make(frozen);
  make(moving);
  lpbf::sph::MovingConduction op(moving.g, 0.3 * kP);
  const lpbf::neighbors::Positions pos{moving.s.x_m.data(), moving.s.y_m.data(), moving.s.z_m.data(), moving.s.n};
  const double dt = 0.1 * frozen.mat.min_rhoc_over_k(300.0, 3000.0) * frozen.g.h_m * frozen.g.h_m;
  const double E0 = moving.stored_J();
  for (int n = 0; n < 200; ++n) {
    frozen.step(dt);
    op.update(pos, moving.box);
    op.add_power(pos, moving.box, {moving.s.T_K.data(), moving.s.k_W_per_mK.data(), moving.s.volume_m3.data()}, nullptr,
                 moving.s.power_W.data(), moving.rows.data(), moving.rows.size());
    lpbf::core::advance_enthalpy(moving.s, moving.mat, dt, moving.rows.data(), moving.rows.size());
  }
  double max_diff = 0.0;
  for (std::size_t i = 0; i < frozen.s.n; ++i)
    max_diff = std::max(max_diff, std::abs(frozen.s.T_K[i] - moving.s.T_K[i]));
  EXPECT_LT(max_diff, 1e-3);   // K, of a 1900 K contrast
  EXPECT_LT(std::abs(moving.stored_J() - E0), 1e-12 * E0);
  EXPECT_EQ(op.list().rebuilds(), 1u);   // nothing moved: built once
}

TEST(Conduction, FrozenSweepMatchesThePairSumWhateverRowsAreListed) {
  // The frozen sweep against the pair sum of the Cleary-Monaghan form written out in long double
  // (physics.md 2.1, P_a = sum_b g_ab k_a k_b / (k_a + k_b) (T_b - T_a)) on a block at random
  // temperatures; over every row (T and k interleaved first) and over every 11th row (read in
  // place) it must give the same bits for the rows both list, and nothing to the others.
  ThermalRig rig(MaterialSpec{}, true, kP);
  rig.add_block({0, 0, 0}, {12, 11, 10});
  rig.finalise(300.0);
  const std::size_t n = rig.s.n;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> hot(300.0, 3000.0);
  for (std::size_t i = 0; i < n; ++i) rig.set_T(i, hot(rng));
  const double* T = rig.s.T_K.data();
  const double* k = rig.s.k_W_per_mK.data();
  std::vector<double> all(n, 0.0), some(n, 0.0);
  rig.op.add_power(T, k, all.data(), rig.rows.data(), n);
  std::vector<std::uint32_t> every11;
  for (std::uint32_t i = 0; i < n; i += 11) every11.push_back(i);
  ASSERT_LT(every11.size() * 8, n);   // the in-place reads
  rig.op.add_power(T, k, some.data(), every11.data(), every11.size());
  const auto& pl = rig.op.pairs();
  const std::vector<float> w = rig.op.full_weights();
  double scale = 0.0, diff = 0.0;
  for (std::size_t a = 0; a < n; ++a) {
    long double ref = 0.0L;
    for (std::size_t j = pl.row_start[a]; j < pl.row_start[a + 1]; ++j) {
      const std::uint32_t b = pl.col[j];
      const long double ka = k[a], kb = k[b];
      ref += static_cast<long double>(w[j]) * ka * kb / (ka + kb) * (static_cast<long double>(T[b]) - T[a]);
    }
    scale = std::max(scale, std::abs(double(ref)));
    diff = std::max(diff, std::abs(all[a] - double(ref)));
  }
  ASSERT_GT(scale, 0.0);
  EXPECT_LT(diff / scale, 1e-13);
  std::size_t next = 0;
  for (std::size_t a = 0; a < n; ++a) {
    if (next < every11.size() && every11[next] == a) {
      EXPECT_EQ(some[a], all[a]) << a;
      ++next;
    } else {
      EXPECT_EQ(some[a], 0.0) << a;
    }
  }
}

namespace {
// The full-row pair sum (every pair met from both ends, as the operator's rows were before they
// stored each pair once), with each row's sum of |terms| as its round-off scale.
struct FullRows {
  std::vector<double> P, scale;
};
FullRows full_row_sum(const lpbf::sph::FrozenConduction& op, const double* T, const double* k) {
  const auto& pl = op.pairs();
  const std::vector<float> w = op.full_weights();
  FullRows r{std::vector<double>(pl.rows(), 0.0), std::vector<double>(pl.rows(), 0.0)};
  for (std::size_t a = 0; a < pl.rows(); ++a)
    for (std::size_t j = pl.row_start[a]; j < pl.row_start[a + 1]; ++j) {
      const std::uint32_t b = pl.col[j];
      const double term = double(w[j]) * (k[a] * k[b] / (k[a] + k[b])) * (T[b] - T[a]);
      r.P[a] += term;
      r.scale[a] += std::abs(term);
    }
  return r;
}

// A powder-bed-like set: a jittered plate with lattice-aligned grains of 4^3 particles resting on
// it at random offsets (contact conduction only where they touch), random temperatures across
// the melting range. Large enough for the parallel sweep and several row blocks.
void bed_like(ThermalRig& rig, std::uint32_t seed) {
  std::mt19937 rng(seed);
  rig.add_block({0, 0, 0}, {32, 32, 16});
  std::uniform_real_distribution<double> off(0.0, 1.0);
  std::int32_t grain = 1;
  for (int gx = 0; gx < 6; ++gx)
    for (int gy = 0; gy < 6; ++gy)
      rig.add_block({(0.4 + 5.2 * gx + 0.6 * off(rng)) * kP, (0.4 + 5.2 * gy + 0.6 * off(rng)) * kP, (16.0 + 0.3 * off(rng)) * kP},
                    {4, 4, 4}, 0, grain++);
  std::uniform_real_distribution<double> J(-0.15 * kP, 0.15 * kP);
  for (std::size_t i = 0; i < rig.s.n; ++i) {
    rig.s.x_m[i] += J(rng);
    rig.s.y_m[i] += J(rng);
    rig.s.z_m[i] += J(rng);
  }
  rig.g.contact_m = 1.0 * kP * (1.0 + 1e-9);
  rig.finalise(300.0);
  std::uniform_real_distribution<double> hot(300.0, 3000.0);
  for (std::size_t i = 0; i < rig.s.n; ++i) rig.set_T(i, hot(rng));
}

// A graded 1p / 2p / 4p plate block (per-particle h, pairs between unequal particles).
void graded_block(ThermalRig& rig, std::uint32_t seed) {
  rig.add_block({0, 0, -32 * kP}, {4, 4, 4}, 0, lpbf::core::kPlateGrain, 4 * kP);
  rig.add_block({0, 0, -16 * kP}, {8, 8, 4}, 0, lpbf::core::kPlateGrain, 2 * kP);
  rig.add_block({0, 0, -8 * kP}, {16, 16, 8});
  rig.finalise(300.0);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> hot(300.0, 3000.0);
  for (std::size_t i = 0; i < rig.s.n; ++i) rig.set_T(i, hot(rng));
}

// Checks the sweep over `rows` against the full-row sum: every listed row within 1e-12 of its
// own sum of |terms|, every other row untouched; returns the powers.
std::vector<double> expect_matches_full_rows(ThermalRig& rig, const std::vector<std::uint32_t>& rows, const char* what) {
  const std::size_t n = rig.s.n;
  const double* T = rig.s.T_K.data();
  const double* k = rig.s.k_W_per_mK.data();
  const FullRows ref = full_row_sum(rig.op, T, k);
  std::vector<double> P(n, 0.0);
  rig.op.add_power(T, k, P.data(), rows.data(), rows.size());
  std::vector<char> listed(n, 0);
  for (const auto a : rows) listed[a] = 1;
  double worst = 0.0;
  std::size_t untouched = 0;
  for (std::size_t a = 0; a < n; ++a) {
    if (!listed[a]) {
      untouched += P[a] == 0.0;
      continue;
    }
    EXPECT_GT(ref.scale[a], 0.0) << what << " row " << a;
    worst = std::max(worst, std::abs(P[a] - ref.P[a]) / ref.scale[a]);
  }
  ::testing::Test::RecordProperty(std::string(what) + "_max_rel_diff", ::testing::PrintToString(worst));
  EXPECT_LT(worst, 1e-12) << what;
  EXPECT_EQ(untouched, n - rows.size()) << what << ": only listed rows get power";
  return P;
}
}  // namespace

TEST(Conduction, HalfListSweepMatchesTheFullRowsAndConservesEnergy) {
  // Each pair is stored once and its flux added to both ends: on a graded 1p/2p/4p block and on
  // a bed-like irregular set (contact between grains, > 16 384 particles: the parallel sweep
  // over several coloured row blocks) the powers must equal the full-row pair sum to round-off,
  // sum to zero to round-off (a closed body: every pair power antisymmetric), and be the same
  // bits on one thread as on two.
  for (const bool bed : {false, true}) {
    ThermalRig rig(MaterialSpec{}, true, kP);
    if (bed)
      bed_like(rig, 7);
    else
      graded_block(rig, 7);
    const std::size_t n = rig.s.n;
    if (bed) {
      ASSERT_GE(n, lpbf::kParallelMin);
      ASSERT_GE(rig.op.blocks(), 4u) << "several blocks of each colour";
    }
    const char* what = bed ? "bed" : "graded";
    const std::vector<double> P = expect_matches_full_rows(rig, rig.rows, what);
    double sum = 0.0, sum_abs = 0.0;
    for (const double p : P) {
      sum += p;
      sum_abs += std::abs(p);
    }
    ASSERT_GT(sum_abs, 0.0);
    EXPECT_LT(std::abs(sum) / sum_abs, 1e-12) << what;
    const int saved = omp_get_max_threads();
    for (const int threads : {1, 2}) {
      omp_set_num_threads(threads);
      std::vector<double> again(n, 0.0);
      rig.op.add_power(rig.s.T_K.data(), rig.s.k_W_per_mK.data(), again.data(), rig.rows.data(), n);
      EXPECT_TRUE(again == P) << what << ": " << threads << " thread(s)";
    }
    omp_set_num_threads(saved);
    // The stored pairs are half the neighbour entries.
    EXPECT_EQ(2 * rig.op.stored_pairs(), rig.op.pairs().nnz()) << what;
  }
}

TEST(Conduction, HalfListSweepOverASubsetGivesPowerOnlyToListedRows) {
  // An active set: a listed row gets the flux of every pair it is in, also from unlisted
  // neighbours below it in index order (whose stored rows hold the pair), and an unlisted row
  // gets nothing. Every 11th row (T and k read in place, one thread), then all but every 9th
  // row, shuffled (T and k interleaved first, the parallel sweep), against the full-row sum and
  // bit for bit against the sweep over every row.
  ThermalRig rig(MaterialSpec{}, true, kP);
  bed_like(rig, 11);
  const std::size_t n = rig.s.n;
  const std::vector<double> all = expect_matches_full_rows(rig, rig.rows, "all rows");
  std::vector<std::uint32_t> sparse, most;
  for (std::uint32_t i = 3; i < n; i += 11) sparse.push_back(i);
  for (std::uint32_t i = 0; i < n; ++i)
    if (i % 9 != 4) most.push_back(i);
  std::shuffle(most.begin(), most.end(), std::mt19937(2));
  ASSERT_LT(sparse.size() * 8, n);
  ASSERT_GE(most.size(), lpbf::kParallelMin);
  for (const auto* rows : {&sparse, &most}) {
    const std::vector<double> some = expect_matches_full_rows(rig, *rows, rows == &sparse ? "every 11th" : "all but every 9th");
    std::size_t same = 0;
    for (const auto a : *rows) same += some[a] == all[a];
    EXPECT_EQ(same, rows->size()) << "the same bits as the sweep over every row";
  }
}

TEST(Conduction, HalfListSweepInAScatteredIndexOrderFallsBackToOneBlock) {
  // Particles in a random index order: a stored pair can span nearly all of them, so the row
  // blocks cannot be coloured for two threads and the sweep runs as one or two blocks, in
  // order. The powers must be those of the same body in lattice order, particle for particle,
  // to round-off.
  ThermalRig ordered(MaterialSpec{}, true, kP), shuffled(MaterialSpec{}, true, kP);
  bed_like(ordered, 5);
  const std::size_t n = ordered.s.n;
  std::vector<std::uint32_t> perm(n);
  std::iota(perm.begin(), perm.end(), 0u);
  std::shuffle(perm.begin(), perm.end(), std::mt19937(9));
  bed_like(shuffled, 5);   // the same body, then permuted (new i <- old perm[i])
  shuffled.s.permute(perm);
  const lpbf::neighbors::Positions p{shuffled.s.x_m.data(), shuffled.s.y_m.data(), shuffled.s.z_m.data(), n};
  shuffled.op.build(p, shuffled.box, shuffled.g, shuffled.s.volume_m3.data(), shuffled.s.grain_id.data());
  ASSERT_GE(ordered.op.blocks(), 4u);
  ASSERT_LE(shuffled.op.blocks(), 2u) << "the fallback: no two same-colour blocks";
  const std::vector<double> P_ordered = expect_matches_full_rows(ordered, ordered.rows, "ordered");
  const std::vector<double> P_shuffled = expect_matches_full_rows(shuffled, shuffled.rows, "shuffled");
  const FullRows ref = full_row_sum(ordered.op, ordered.s.T_K.data(), ordered.s.k_W_per_mK.data());
  double worst = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    worst = std::max(worst, std::abs(P_shuffled[i] - P_ordered[perm[i]]) / ref.scale[perm[i]]);
  EXPECT_LT(worst, 1e-12);
}

TEST(Conduction, CachedWeightsMatchAFreshBuildWhileBodiesMove) {
  // The moving path keeps each pair's weight until one end moves. A grain slides over a plate
  // (partial list rebuilds every other step), rests, then part of the plate jitters, and every
  // other step sweeps only half the rows: at each step the powers must equal those of a CSR
  // built afresh at the current positions, and most weights must have come from the cache.
  ThermalRig rig(MaterialSpec{}, true, kP);
  rig.add_block({0, 0, 0}, {10, 10, 6});
  rig.add_block({3 * kP, 3 * kP, 6 * kP}, {4, 4, 4}, 0, 3);
  rig.finalise(300.0);
  rig.g.contact_m = 1.0 * kP * (1.0 + 1e-9);
  const std::size_t n = rig.s.n;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> hot(300.0, 2500.0), jitter(-0.02 * kP, 0.02 * kP);
  for (std::size_t i = 0; i < n; ++i) rig.set_T(i, hot(rng));
  lpbf::sph::MovingConduction op(rig.g, 0.3 * kP);
  const lpbf::neighbors::Positions pos{rig.s.x_m.data(), rig.s.y_m.data(), rig.s.z_m.data(), n};
  const lpbf::sph::ThermalFields fields{rig.s.T_K.data(), rig.s.k_W_per_mK.data(), rig.s.volume_m3.data()};
  std::vector<double> fresh(n);
  double worst = 0.0;
  for (int step = 0; step < 30; ++step) {
    for (std::size_t i = 0; i < n; ++i) {
      if (step < 10 && rig.s.grain_id[i] == 3) rig.s.x_m[i] += 0.08 * kP;
      if (step >= 20 && rig.s.grain_id[i] != 3 && rig.s.z_m[i] > 4 * kP) rig.s.z_m[i] += jitter(rng);
    }
    const std::size_t nrows = step % 2 ? n / 2 : n;
    op.update(pos, rig.box);
    std::fill(rig.s.power_W.begin(), rig.s.power_W.end(), 0.0);
    op.add_power(pos, rig.box, fields, rig.s.grain_id.data(), rig.s.power_W.data(), rig.rows.data(), nrows);
    lpbf::sph::FrozenConduction built;
    built.build(pos, rig.box, rig.g, rig.s.volume_m3.data(), rig.s.grain_id.data());
    std::fill(fresh.begin(), fresh.end(), 0.0);
    built.add_power(rig.s.T_K.data(), rig.s.k_W_per_mK.data(), fresh.data(), rig.rows.data(), nrows);
    double scale = 0.0, diff = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      scale = std::max(scale, std::abs(fresh[i]));
      diff = std::max(diff, std::abs(fresh[i] - rig.s.power_W[i]));
    }
    ASSERT_GT(scale, 0.0);
    worst = std::max(worst, diff / scale);
  }
  EXPECT_LT(worst, 1e-6);   // float-rounded weights on both paths, summed in a different order
  EXPECT_GT(op.list().partial_rebuilds(), 3u);
  const double recomputed = double(op.weights_recomputed()) / double(op.weights_visited());
  EXPECT_LT(recomputed, 0.3);
  EXPECT_GT(recomputed, 0.0);
}

TEST(Conduction, MovingSweepOnReferencePositionsMatchesAFreshBuild) {
  // A melt pool under flying droplets, periodic in x and y: the top three layers of a plate drift
  // every step, each particle at its own velocity below skin / 2 per step, and four droplets fly
  // over them at 0.4 p per step across the periodic sides, so the list is updated every step but
  // searches again only the droplets and the drifters past skin / 2 of their own reference. At
  // every step the powers must equal those of a CSR built afresh at the current positions.
  const std::size_t side = 10;
  const double L = side * kP;
  ThermalRig rig(MaterialSpec{}, true, kP);
  rig.add_block({0, 0, 0}, {side, side, 6});
  const std::size_t plate = rig.s.n;
  rig.add_block({0.5 * kP, 1.5 * kP, 6.4 * kP}, {4, 1, 1});
  rig.finalise(300.0, true, {0, 0}, {L, L});
  const std::size_t n = rig.s.n;
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> hot(300.0, 2500.0), slow(-0.025 * kP, 0.025 * kP);
  for (std::size_t i = 0; i < n; ++i) rig.set_T(i, hot(rng));
  std::vector<double> vx(n, 0.0), vy(n, 0.0), vz(n, 0.0);
  std::size_t drifters = 0;
  for (std::size_t i = 0; i < plate; ++i)
    if (rig.s.z_m[i] > 2.5 * kP) {
      vx[i] = slow(rng);
      vy[i] = slow(rng);
      vz[i] = 0.2 * slow(rng);
      ++drifters;
    }
  for (std::size_t i = plate; i < n; ++i) {
    vx[i] = 0.4 * kP;
    vy[i] = 0.1 * kP;
  }
  lpbf::sph::MovingConduction op(rig.g, 0.3 * kP);
  const lpbf::neighbors::Positions pos{rig.s.x_m.data(), rig.s.y_m.data(), rig.s.z_m.data(), n};
  const lpbf::sph::ThermalFields fields{rig.s.T_K.data(), rig.s.k_W_per_mK.data(), rig.s.volume_m3.data()};
  const auto wrap = [&](double v) { return v < 0.0 ? v + L : v >= L ? v - L : v; };
  op.update(pos, rig.box);
  const std::size_t searched0 = op.list().rows_searched();
  std::vector<double> fresh(n);
  double worst = 0.0;
  const int steps = 24;
  for (int step = 0; step < steps; ++step) {
    for (std::size_t i = 0; i < n; ++i) {
      rig.s.x_m[i] = wrap(rig.s.x_m[i] + vx[i]);
      rig.s.y_m[i] = wrap(rig.s.y_m[i] + vy[i]);
      rig.s.z_m[i] += vz[i];
    }
    ASSERT_TRUE(op.update(pos, rig.box));
    std::fill(rig.s.power_W.begin(), rig.s.power_W.end(), 0.0);
    op.add_power(pos, rig.box, fields, nullptr, rig.s.power_W.data(), rig.rows.data(), n);
    lpbf::sph::FrozenConduction built;
    built.build(pos, rig.box, rig.g, rig.s.volume_m3.data());
    std::fill(fresh.begin(), fresh.end(), 0.0);
    built.add_power(rig.s.T_K.data(), rig.s.k_W_per_mK.data(), fresh.data(), rig.rows.data(), n);
    double scale = 0.0, diff = 0.0, net = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      scale = std::max(scale, std::abs(fresh[i]));
      diff = std::max(diff, std::abs(fresh[i] - rig.s.power_W[i]));
      net += rig.s.power_W[i];
    }
    ASSERT_GT(scale, 0.0);
    EXPECT_LT(std::abs(net), 1e-9 * scale * double(n)) << "pairwise antisymmetric: the powers sum to zero";
    worst = std::max(worst, diff / scale);
  }
  EXPECT_LT(worst, 1e-6);   // float-rounded weights on both paths, summed in a different order
  EXPECT_EQ(op.list().partial_rebuilds(), std::size_t(steps));
  const double searched_per_step = double(op.list().rows_searched() - searched0) / steps;
  EXPECT_LT(searched_per_step, 0.3 * double(drifters)) << "the drifters are not searched every step";
}

TEST(Conduction, MeltParkedOutsideTheDomainConductsWithNothing) {
  // Two hot particles parked (core::kDepartedGrain) 0.05 p apart, touching a cold block: the
  // moving path gives them, and the block from them, exactly no power; the block still conducts.
  ThermalRig rig(MaterialSpec{}, true, kP);
  rig.add_block({0, 0, 0}, {6, 6, 6});
  rig.add_block({2.5 * kP, 2.5 * kP, 6 * kP}, {1, 1, 1}, 0, lpbf::core::kDepartedGrain);
  rig.add_block({2.55 * kP, 2.5 * kP, 6 * kP}, {1, 1, 1}, 0, lpbf::core::kDepartedGrain);
  rig.finalise(300.0);
  const std::size_t n = rig.s.n;
  rig.set_T(n - 2, 3000.0);
  rig.set_T(n - 1, 1000.0);
  rig.set_T(0, 1500.0);   // a hot corner inside the block
  lpbf::sph::MovingConduction op(rig.g, 0.3 * kP);
  const lpbf::neighbors::Positions pos{rig.s.x_m.data(), rig.s.y_m.data(), rig.s.z_m.data(), n};
  op.update(pos, rig.box);
  std::fill(rig.s.power_W.begin(), rig.s.power_W.end(), 0.0);
  op.add_power(pos, rig.box, {rig.s.T_K.data(), rig.s.k_W_per_mK.data(), rig.s.volume_m3.data()}, rig.s.grain_id.data(),
               rig.s.power_W.data(), rig.rows.data(), rig.rows.size());
  EXPECT_EQ(rig.s.power_W[n - 2], 0.0);
  EXPECT_EQ(rig.s.power_W[n - 1], 0.0);
  double block_sum = 0.0, block_abs = 0.0;
  for (std::size_t i = 0; i + 2 < n; ++i) {
    block_sum += rig.s.power_W[i];
    block_abs += std::abs(rig.s.power_W[i]);
  }
  EXPECT_GT(block_abs, 0.0);                         // the corner does conduct
  EXPECT_LT(std::abs(block_sum), 1e-12 * block_abs);  // and nothing came in from the parked pair
}

TEST(Conduction, MeltParkedOutsideTheDomainDoesNotBoundTheConductionStep) {
  // A parked particle at 4600 K (rho c / k = 1.7e4 s/m^2, a quarter of the cold block's) keeps
  // its temperature (it conducts with nothing) and must not shrink the step of the rest; the
  // same particle in the block does.
  MaterialSpec spec;
  spec.temperature_cap_K = 4650.0;   // 1.5 T_b: the cap with recoil
  for (const bool parked : {true, false}) {
    ThermalRig rig(spec, true, kP);
    rig.add_block({0, 0, 0}, {4, 4, 4});
    rig.add_block({0, 0, 8 * kP}, {1, 1, 1}, 0, parked ? lpbf::core::kDepartedGrain : lpbf::core::kPlateGrain);
    rig.finalise(300.0);
    const std::size_t hot = rig.s.n - 1;
    rig.set_T(hot, 4600.0);
    std::fill(rig.s.power_W.begin(), rig.s.power_W.end(), 0.0);
    const auto u = lpbf::core::advance_enthalpy(rig.s, rig.mat, 1e-9, rig.rows.data(), rig.rows.size());
    const double cold = rig.mat.rho(300.0) * rig.mat.cp(300.0) / rig.mat.k(300.0);
    const double hot_ratio = rig.mat.rho(4600.0) * rig.mat.cp(4600.0) / rig.mat.k(4600.0);
    ASSERT_LT(hot_ratio, 0.5 * cold);
    EXPECT_NEAR(u.min_rhoc_over_k, parked ? cold : hot_ratio, 1e-9 * cold) << parked;
  }
}

TEST(Conduction, TwoSlabsWithConductivityRatioTenCarryTheSeriesFlux) {
  // Steady conduction through slab A (k1) on slab B (k2 = 10 k1) between two Dirichlet layers:
  // q = (T_h - T_c) / (L_A / k1 + L_B / k2), continuous across the interface (physics.md 2.5).
  // The Dirichlet values sit at the first fixed layers (p / 2 outside each slab), so each slab
  // is L + p / 2 long in the discrete problem.
  const double k1 = 3.0, k2 = 30.0, rho = 4000.0, c = 700.0;
  ThermalRig rig(MaterialSpec::constant(k2, rho, c, 0.0, 1878.0, 1933.0), false, kP);
  const std::size_t lat = 8, cells = 10;
  const double L = cells * kP, Th = 1300.0, Tc = 300.0;
  rig.add_block({0, 0, -3 * kP}, {lat, lat, 3}, flag::fixed_T);   // cold
  rig.add_block({0, 0, 0}, {lat, lat, cells});                    // B
  rig.add_block({0, 0, L}, {lat, lat, cells});                    // A
  rig.add_block({0, 0, 2 * L}, {lat, lat, 3}, flag::fixed_T);     // hot
  rig.finalise(Tc, true, {0, 0}, {lat * kP, lat * kP});
  const double LA = L + 0.5 * kP, LB = L + 0.5 * kP;
  const double q = (Th - Tc) / (LA / k1 + LB / k2);
  const double Ti = Tc + q * LB / k2;
  auto k_of = [&](std::size_t i) { return rig.s.z_m[i] > L ? k1 : k2; };
  for (std::size_t i = 0; i < rig.s.n; ++i) {
    const double z = rig.s.z_m[i];
    rig.set_T(i, z < 0 ? Tc : z > 2 * L ? Th : z < L ? Ti - q * (L - z) / k2 : Ti + q * (z - L) / k1);
  }
  const double dt = 0.1 * rho * c * rig.g.h_m * rig.g.h_m / k2;
  const auto reset_k = [&] {
    for (std::size_t i = 0; i < rig.s.n; ++i) rig.s.k_W_per_mK[i] = k_of(i);
  };
  reset_k();
  for (int n = 0; n < 12000; ++n) {
    rig.step(dt);
    reset_k();
  }
  // Heat flux through horizontal planes: sum of pair powers from below the plane to above it.
  const auto& pl = rig.op.pairs();
  const std::vector<float> w = rig.op.full_weights();
  auto plane_flux = [&](double zc) {
    double P = 0.0;
    for (std::size_t a = 0; a < rig.s.n; ++a) {
      if (rig.s.z_m[a] < zc) continue;
      for (std::size_t j = pl.row_start[a]; j < pl.row_start[a + 1]; ++j) {
        const auto b = pl.col[j];
        if (rig.s.z_m[b] >= zc) continue;
        const double ka = rig.s.k_W_per_mK[a], kb = rig.s.k_W_per_mK[b];
        P += w[j] * (ka * kb / (ka + kb)) * (rig.s.T_K[b] - rig.s.T_K[a]);
      }
    }
    return -P / (lat * kP * lat * kP);   // downward flux, W/m^2
  };
  const double q_A = plane_flux(1.5 * L), q_I = plane_flux(L), q_B = plane_flux(0.5 * L);
  RecordProperty("interface_flux_ratio", std::to_string(q_I / q));
  EXPECT_NEAR(q_I / q, 1.0, 0.05) << "interface flux vs series-resistance flux";
  EXPECT_NEAR(q_A / q_B, 1.0, 0.005) << "steady: same flux in both slabs";
  EXPECT_NEAR(q_I / q_A, 1.0, 0.005);
  // Interface temperature (mean of the two layers beside it, linearly interpolated).
  double T_below = 0, T_above = 0;
  int nb = 0, na = 0;
  for (std::size_t i = 0; i < rig.s.n; ++i) {
    if (std::abs(rig.s.z_m[i] - (L - 0.5 * kP)) < 1e-3 * kP) T_below += rig.s.T_K[i], ++nb;
    if (std::abs(rig.s.z_m[i] - (L + 0.5 * kP)) < 1e-3 * kP) T_above += rig.s.T_K[i], ++na;
  }
  EXPECT_NEAR(0.5 * (T_below / nb + T_above / na), Ti, 0.05 * (Th - Tc));
}

TEST(Conduction, NeumannMeltingFrontWithNarrowMushyZone) {
  // One-phase Stefan problem (physics.md 11.3): solid at the melting point, wall at T_m + 100 K
  // (the wall is the first fixed layer, p / 2 above z = 0);
  // front X = 2 lambda sqrt(alpha_l t), lambda = 0.36430 for St = 0.2902 (c_l = 830, L = 286 kJ/kg).
  const double k = 30.0, rho = 4000.0, c = 830.0, L = 286e3, alpha = k / (rho * c);
  const double Ts = 1878.0, Tl = Ts + 1.0, Tm = 0.5 * (Ts + Tl), dT = 100.0, lambda = 0.36430;
  ASSERT_NEAR(c * dT / L, 0.2902, 1e-4);
  ThermalRig rig(MaterialSpec::constant(k, rho, c, L, Ts, Tl), true, kP);
  const std::size_t lateral = 8;
  semi_infinite_column(rig, 30, lateral, Ts, Tm + dT);
  const double dt = rig.stable_dt(Ts);
  const double t_end = std::pow(20.0 * kP / (2.0 * lambda), 2) / alpha;
  const std::size_t columns = lateral * lateral;
  for (double frac : {0.25, 0.5, 1.0}) {
    while (rig.t_s < frac * t_end) rig.step(dt);
    double melted = 0.0;   // melted depth = p * sum of liquid fractions per column
    for (std::size_t i = 0; i < rig.s.n; ++i)
      if (!(rig.s.flags[i] & flag::fixed_T)) melted += rig.mat.liquid_fraction(rig.s.T_K[i]);
    const double X = melted * kP / columns + kSurface;   // front depth below the wall layer
    const double X_exact = 2.0 * lambda * std::sqrt(alpha * rig.t_s);
    RecordProperty("front_ratio_" + std::to_string(frac), std::to_string(X / X_exact));
    EXPECT_NEAR(X / X_exact, 1.0, 0.03) << "t = " << rig.t_s << " X = " << X << " exact " << X_exact;
  }
}
