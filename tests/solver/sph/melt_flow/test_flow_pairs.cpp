// melt_flow's region kept up to date (sph::RegionUpdates) against the region built from scratch
// (sph::RegionRebuild) and against brute-force distances, through a sequence of melting,
// freezing, drifting, a fast droplet, departures and moving solids; and a melted track run both
// ways (numerics.flow_region_updates).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "solver/core/kernels.hpp"
#include "solver/core/particles.hpp"
#include "solver/io/scene.hpp"
#include "solver/run/simulation.hpp"
#include "solver/sph/flow_pairs.hpp"

namespace {

using lpbf::core::kDepartedGrain;
using lpbf::core::kLiquidGrain;
using lpbf::neighbors::Box;

constexpr double kP = 5e-6;                                      // spacing [m]
constexpr double kSupport = lpbf::sph::kKernelSupport * 1.3 * kP;     // 2h
constexpr double kSkin = 0.3 * kP;
constexpr double kRadius = kSupport + kSkin;                     // the region's pair radius

struct Bed {
  std::vector<double> x, y, z;
  std::vector<std::int32_t> grain;
  Box box;
  std::size_t n() const { return x.size(); }
  lpbf::sph::RegionSource source() const { return {x.data(), y.data(), z.data(), grain.data(), n()}; }
  double d2(std::size_t a, std::size_t b) const {
    const double dx = box.wrap(0, x[a] - x[b]), dy = box.wrap(1, y[a] - y[b]), dz = z[a] - z[b];
    return dx * dx + dy * dy + dz * dz;
  }
};

// A jittered lattice n x n x nz, periodic in x (and y if asked), solid (grain 0).
Bed make_bed(int n, int nz, bool periodic_y, std::mt19937& rng) {
  std::uniform_real_distribution<double> jitter(-0.05 * kP, 0.05 * kP);
  Bed b;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        b.x.push_back((i + 0.5) * kP + jitter(rng));
        b.y.push_back((j + 0.5) * kP + jitter(rng));
        b.z.push_back((k + 0.5) * kP + jitter(rng));
        b.grain.push_back(0);
      }
  b.box.hi[0] = b.box.hi[1] = n * kP;
  b.box.lo[2] = -2 * kP;
  b.box.hi[2] = (nz + 8) * kP;
  b.box.periodic[0] = true;
  b.box.periodic[1] = periodic_y;
  return b;
}

std::vector<std::uint32_t> fluid_of(const Bed& b) {
  std::vector<std::uint32_t> f;
  for (std::size_t i = 0; i < b.n(); ++i)
    if (b.grain[i] == kLiquidGrain) f.push_back(static_cast<std::uint32_t>(i));
  return f;
}

struct Region {
  std::vector<std::uint32_t> global;
  std::size_t n_fluid = 0;
  lpbf::neighbors::PairList pairs;
  lpbf::sph::RegionRows rows() { return {global, n_fluid, pairs}; }
  // Row r's neighbours as particle indices, sorted.
  std::vector<std::uint32_t> row(std::size_t r) const {
    std::vector<std::uint32_t> v;
    for (std::size_t j = pairs.row_start[r]; j < pairs.row_start[r + 1]; ++j) v.push_back(global[pairs.col[j]]);
    std::sort(v.begin(), v.end());
    return v;
  }
};

// The kept region equals the rebuilt one row by row (as sets), holds every fluid-fluid and
// fluid-solid pair within the support (brute force), and no wall-wall pair.
void expect_same_region(const Bed& b, const Region& kept, const Region& fresh, int step) {
  ASSERT_EQ(kept.n_fluid, fresh.n_fluid) << step;
  ASSERT_EQ(kept.global, fresh.global) << step;
  for (std::size_t r = 0; r < kept.global.size(); ++r) ASSERT_EQ(kept.row(r), fresh.row(r)) << "step " << step << " row " << r;
  std::vector<std::int32_t> row_of(b.n(), -1);
  for (std::size_t r = 0; r < kept.global.size(); ++r) row_of[kept.global[r]] = static_cast<std::int32_t>(r);
  for (std::size_t r = kept.n_fluid; r < kept.global.size(); ++r)
    for (std::size_t j = kept.pairs.row_start[r]; j < kept.pairs.row_start[r + 1]; ++j)
      ASSERT_LT(kept.pairs.col[j], kept.n_fluid) << "wall-wall pair, step " << step;
  const double S2 = kSupport * kSupport;
  for (std::size_t r = 0; r < kept.n_fluid; ++r) {
    const auto have = kept.row(r);
    const std::uint32_t a = kept.global[r];
    for (std::size_t q = 0; q < b.n(); ++q) {
      if (q == a || b.grain[q] == kDepartedGrain || b.d2(a, q) >= S2) continue;
      ASSERT_TRUE(std::binary_search(have.begin(), have.end(), static_cast<std::uint32_t>(q)))
          << "step " << step << ": " << a << "-" << q << " within the support is missing";
      ASSERT_GE(row_of[q], 0);
    }
  }
}

// The list is exactly the non-wall-wall pairs whose references are within radius + skin, every
// member within skin / 2 of its reference, every wall listed with a fluid neighbour.
void expect_list_at_references(const Bed& b, const lpbf::sph::RegionUpdates& u, int step) {
  const auto list = u.list();
  const double Ri2 = (kRadius + kSkin) * (kRadius + kSkin);
  for (const auto& e : list) {
    const double dx = b.box.wrap(0, b.x[e.particle] - e.x0), dy = b.box.wrap(1, b.y[e.particle] - e.y0);
    const double dz = b.z[e.particle] - e.z0;
    ASSERT_LE(dx * dx + dy * dy + dz * dz, 0.25 * kSkin * kSkin * (1 + 1e-12)) << step;
    ASSERT_EQ(e.fluid, b.grain[e.particle] == kLiquidGrain) << step;
    if (!e.fluid) ASSERT_FALSE(e.neighbours.empty()) << "a wall without fluid neighbours stayed, step " << step;
    std::set<std::uint32_t> want;
    for (const auto& o : list) {
      if (o.particle == e.particle || (!e.fluid && !o.fluid)) continue;
      const double ox = b.box.wrap(0, e.x0 - o.x0), oy = b.box.wrap(1, e.y0 - o.y0), oz = e.z0 - o.z0;
      if (ox * ox + oy * oy + oz * oz < Ri2) want.insert(o.particle);
    }
    const std::set<std::uint32_t> have(e.neighbours.begin(), e.neighbours.end());
    ASSERT_EQ(have.size(), e.neighbours.size()) << "a pair listed twice, step " << step;
    ASSERT_EQ(have, want) << "step " << step << " particle " << e.particle;
  }
}

// `report_moved`: the moved solids are named to the update (grain_contact's take_moved) and
// move further (0.5 p per step towards the pool, members and non-members); otherwise they are
// bounded by add_solid_motion.
void run_sequence(bool periodic_y, unsigned seed, bool report_moved = false) {
  std::mt19937 rng(seed);
  Bed b = make_bed(20, 10, periodic_y, rng);
  // A pool: the particles within 3.2 p of a point at the top.
  const double cx = 9.7 * kP, cy = 10.2 * kP, cz = 9.5 * kP;
  for (std::size_t i = 0; i < b.n(); ++i) {
    const double dx = b.x[i] - cx, dy = b.y[i] - cy, dz = b.z[i] - cz;
    if (dx * dx + dy * dy + dz * dz < 3.2 * 3.2 * kP * kP) b.grain[i] = kLiquidGrain;
  }
  lpbf::sph::RegionUpdates kept(kRadius, kSkin);
  lpbf::sph::RegionRebuild rebuild;
  Region rk, rf;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::size_t partial_updates = 0, partial_searched = 0, partial_members = 0;
  std::vector<std::uint32_t> droplet, moved;
  for (int step = 0; step < 40; ++step) {
    auto fluid = fluid_of(b);
    if (step > 0) {
      // Drift: every fluid particle a little (some pass skin / 2 over a few steps), a droplet of
      // three fast (half a spacing per step, up and along x across the periodic side).
      for (std::uint32_t a : fluid) {
        b.x[a] += 0.03 * kP * u(rng);
        b.y[a] += 0.03 * kP * u(rng);
        b.z[a] += 0.03 * kP * u(rng);
      }
      if (droplet.empty()) droplet.assign(fluid.end() - 3, fluid.end());
      for (std::uint32_t a : droplet)
        if (b.grain[a] == kLiquidGrain) {
          b.x[a] += 0.5 * kP;
          b.z[a] += 0.15 * kP;
          if (b.x[a] >= b.box.hi[0]) b.x[a] -= b.box.length(0);
        }
      // Melt: solids touching the pool; freeze: a few fluid particles; one departs now and then.
      std::vector<std::uint32_t> candidates, outside;   // solids within 1.2 p of the fluid; 3.3-4.5 p from it
      for (std::size_t i = 0; i < b.n(); ++i) {
        if (b.grain[i] == kLiquidGrain || b.grain[i] == kDepartedGrain) continue;
        double d2 = 1e300;
        for (std::uint32_t a : fluid) d2 = std::min(d2, b.d2(i, a));
        if (d2 < 1.2 * 1.2 * kP * kP) candidates.push_back(static_cast<std::uint32_t>(i));
        if (d2 > 3.3 * 3.3 * kP * kP && d2 < 4.5 * 4.5 * kP * kP) outside.push_back(static_cast<std::uint32_t>(i));
      }
      std::shuffle(outside.begin(), outside.end(), rng);
      std::shuffle(candidates.begin(), candidates.end(), rng);
      for (std::size_t k = 0; k < std::min<std::size_t>(8, candidates.size()); ++k) b.grain[candidates[k]] = kLiquidGrain;
      std::shuffle(fluid.begin(), fluid.end(), rng);
      for (std::size_t k = 0; k < 4 && k < fluid.size(); ++k) b.grain[fluid[k]] = 1;   // a new body
      if (step % 7 == 3) b.grain[fluid[5]] = kDepartedGrain;
      // Solids moving (a grain pushed): two particles by 0.02 p, counted as the module counts them.
      if (step % 3 == 0) {
        for (std::size_t i : {std::size_t(3), std::size_t(b.n() / 2)}) b.y[i] += 0.02 * kP;
        kept.add_solid_motion(0.02 * kP);
      }
      moved.clear();
      if (report_moved) {
        // Walls (members) and solids just outside the list, towards the pool.
        for (std::size_t k = 0; k < 10; ++k) {
          const std::vector<std::uint32_t>& from = k < 4 ? candidates : outside;
          if (from.size() <= k) continue;
          const std::size_t i = from[from.size() - 1 - k];
          if (b.grain[i] == kLiquidGrain || b.grain[i] == kDepartedGrain) continue;
          const double dx = cx - b.x[i], dy = cy - b.y[i], dz = cz - b.z[i], d = std::sqrt(dx * dx + dy * dy + dz * dz);
          if (d < kP) continue;
          b.x[i] += 0.5 * kP * dx / d;
          b.y[i] += 0.5 * kP * dy / d;
          b.z[i] += 0.5 * kP * dz / d;
          moved.push_back(static_cast<std::uint32_t>(i));
        }
        std::sort(moved.begin(), moved.end());
        moved.erase(std::unique(moved.begin(), moved.end()), moved.end());
      }
    }
    fluid = fluid_of(b);
    const std::size_t fresh_before = kept.fresh_builds();
    kept.update(b.source(), b.box, fluid, rk.rows(), report_moved ? &moved : nullptr);
    rebuild.build(b.source(), b.box, fluid, kRadius, rf.rows());
    expect_same_region(b, rk, rf, step);
    expect_list_at_references(b, kept, step);
    if (::testing::Test::HasFatalFailure()) return;
    if (kept.fresh_builds() == fresh_before) {
      ++partial_updates;
      partial_searched += kept.last_searched();
      partial_members += kept.members();
    }
  }
  // Most updates patched the list (named moved solids never call for a fresh build), and
  // searched a small part of it.
  EXPECT_GT(partial_updates, 25u);
  if (report_moved) EXPECT_EQ(kept.fresh_builds(), 1u);
  EXPECT_LT(10 * partial_searched, partial_members) << partial_searched << " of " << partial_members;
  ::testing::Test::RecordProperty("partial_updates", static_cast<int>(partial_updates));
  ::testing::Test::RecordProperty("rows_searched_per_partial_update", static_cast<int>(partial_searched / std::max<std::size_t>(partial_updates, 1)));
}

}  // namespace

TEST(FlowPairs, KeptRegionEqualsTheRebuiltOneThroughMeltFreezeAndMotion) { run_sequence(false, 7); }
TEST(FlowPairs, KeptRegionEqualsTheRebuiltOneAcrossPeriodicSides) { run_sequence(true, 11); }
TEST(FlowPairs, KeptRegionFollowsTheSolidsItIsToldMoved) { run_sequence(false, 13, true); }

namespace {
nlohmann::json track(const std::string& updates) {
  // tests/solver/sph/melt_flow/test_melt_flow_scene.cpp's melted track (no recoil: deterministic
  // flow), the region kept or rebuilt.
  return lpbf::io::load_scene_string(
      "", "t.toml",
      {"domain.size_m=[0.3e-3, 0.2e-3]", "domain.plate_thickness_m=60e-6", "laser.path=[[0.08e-3, 0.1e-3], [0.22e-3, 0.1e-3]]",
       "laser.cool_down_s=0.02e-3", "numerics.spacing_m=10e-6", "output.snapshots_s=[]", "output.interval_s=0.05e-3",
       R"(physics.enable=["conduction", "phase_change", "radiation", "plate_sink", "melt_flow"])",
       "numerics.flow_region_updates=\"" + updates + "\""});
}
}  // namespace

TEST(FlowPairs, MeltedTrackRunsTheSameWithTheRegionKeptOrRebuilt) {
  lpbf::core::Simulation kept(track("incremental")), rebuilt(track("rebuild"));
  const auto sk = kept.run(), sr = rebuilt.run();
  ASSERT_EQ(sk["status"], "ok");
  ASSERT_EQ(sr["status"], "ok");
  const auto &mk = sk["modules"]["melt_flow"], &mr = sr["modules"]["melt_flow"];
  EXPECT_EQ(mk["region_updates"], "incremental");
  EXPECT_EQ(mr["region_updates"], "rebuild");
  // The same events in the same steps: the pair sets are the same, only their order differs.
  EXPECT_EQ(sk["counts"]["steps"], sr["counts"]["steps"]);
  EXPECT_EQ(mk["sub_steps"], mr["sub_steps"]);
  EXPECT_EQ(mk["melted"], mr["melted"]);
  EXPECT_EQ(mk["frozen"], mr["frozen"]);
  EXPECT_EQ(mk["region_builds"], mr["region_builds"]);
  EXPECT_EQ(mk["max_region_rows"], mr["max_region_rows"]);
  // ... and fewer rows searched.
  EXPECT_LT(2 * mk["region_rows_searched"].get<std::size_t>(), mr["region_rows_searched"].get<std::size_t>());
  for (const auto* s : {&sk, &sr}) EXPECT_LT((*s)["energy"]["max_balance_error_rel"].get<double>(), 1e-9);
  // Positions and velocities differ at round-off (summation order) only.
  const auto &pk = kept.state().particles, &pr = rebuilt.state().particles;
  ASSERT_EQ(pk.n, pr.n);
  double dx = 0.0, dv = 0.0, vmax = 0.0, dT = 0.0;
  for (std::size_t i = 0; i < pk.n; ++i) {
    dx = std::max({dx, std::abs(pk.x_m[i] - pr.x_m[i]), std::abs(pk.y_m[i] - pr.y_m[i]), std::abs(pk.z_m[i] - pr.z_m[i])});
    dv = std::max({dv, std::abs(pk.vx_m_per_s[i] - pr.vx_m_per_s[i]), std::abs(pk.vz_m_per_s[i] - pr.vz_m_per_s[i])});
    vmax = std::max(vmax, std::abs(pr.vx_m_per_s[i]));
    dT = std::max(dT, std::abs(pk.T_K[i] - pr.T_K[i]));
  }
  RecordProperty("max_position_difference_m", ::testing::PrintToString(dx));
  RecordProperty("max_velocity_difference_m_per_s", ::testing::PrintToString(dv));
  RecordProperty("max_temperature_difference_K", ::testing::PrintToString(dT));
  std::cout << "max |dx| " << dx << " m, |dv| " << dv << " m/s (|v| max " << vmax << "), |dT| " << dT << " K\n";
  EXPECT_LT(dx, 1e-9 * 10e-6);
  EXPECT_LT(dT, 1e-6);
}
