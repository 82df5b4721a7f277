// The vapour-depression (keyhole) depth metric on lattice melts whose answer is known: a flat
// periodic melt has none, a square pit three layers deep measures three layers, a droplet thrown
// out of the domain is not a depression, and the steady-window mean weights samples by time.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "solver/metrics/vapour_depression.hpp"
#include "tests/solver/sph/melt_flow/flow_rig.hpp"

using lpbf::metrics::DepressionSample;
using lpbf::metrics::DepressionTrack;
using lpbf::test::FlowRig;

namespace {
constexpr double kP = 5e-6;

struct Measured {
  DepressionSample sample;
  std::vector<double> gx, gy, gz, V;
};
// 16 x 16 periodic tile, melt layers [0, 8) on a wall [-3, 0); surface at z = 8 p.
Measured measure(FlowRig& rig, lpbf::core::Footprint footprint = {}) {
  rig.add_wall({0, 0, -3}, {16, 16, 0});
  rig.finalise(3.3e-3, {16, 16});
  Measured m;
  const std::size_t nf = rig.b.n_fluid;
  m.gx.resize(nf), m.gy.resize(nf), m.gz.resize(nf), m.V.resize(nf);
  lpbf::sph::colour_gradient(rig.c, rig.per, rig.pairs, rig.b, m.gx.data(), m.gy.data(), m.gz.data());
  for (std::size_t a = 0; a < nf; ++a) m.V[a] = rig.b.mass[a] / rig.b.rho[a];
  const lpbf::metrics::InterfaceRows rows{rig.b.x.data(), rig.b.y.data(), rig.b.z.data(), m.V.data(), m.gx.data(),
                                          m.gy.data(),    m.gz.data(),    nf,             rig.c.h_m,   footprint};
  m.sample = lpbf::metrics::vapour_depression(rows, 8 * kP);
  return m;
}
}  // namespace

TEST(VapourDepression, FlatMeltHasNoneAndOnlyItsTopLayerIsInterface) {
  FlowRig rig(kP, 4000.0, 30.0);
  rig.add_fluid({0, 0, 0}, {16, 16, 8});
  const auto m = measure(rig);
  EXPECT_EQ(m.sample.interface_rows, 256u);   // the second layer (|grad c| h = 0.035) is not
  EXPECT_NEAR(m.sample.depth_m, 0.0, 1e-9 * kP);
}

TEST(VapourDepression, SquarePitThreeLayersDeepMeasuresThreeLayers) {
  // Cells 6..9 in x and y removed from the top three layers: the pit floor's top faces lie at 5 p.
  FlowRig rig(kP, 4000.0, 30.0);
  rig.add_fluid({0, 0, 0}, {16, 16, 5});
  for (int k = 5; k < 8; ++k)
    for (int j = 0; j < 16; ++j)
      for (int i = 0; i < 16; ++i)
        if (i < 6 || i >= 10 || j < 6 || j >= 10) rig.add_fluid({i, j, k}, {i + 1, j + 1, k + 1});
  const auto m = measure(rig);
  // The floor's corner particles see the pit walls too; their tilted normals put the interface
  // at most s (1 - 1/sqrt 2) = 0.15 p lower than the floor.
  EXPECT_GE(m.sample.depth_m, 3 * kP * (1 - 1e-9));
  EXPECT_LE(m.sample.depth_m, 3.15 * kP);
}

TEST(VapourDepression, MeltOutsideTheFootprintIsNotADepression) {
  // A flat melt plus a droplet (2 x 2 x 2 particles) that fell below the resolved plate: with the
  // domain as the footprint the depth stays 0; without it the droplet would read as a keyhole.
  auto with_droplet = [] {
    FlowRig rig(kP, 4000.0, 30.0);
    rig.add_fluid({0, 0, 0}, {16, 16, 8});
    rig.add_fluid({4, 4, -32}, {6, 6, -30});
    return rig;
  };
  auto rig = with_droplet();
  const auto inside = measure(rig, {-1e9, 1e9, -1e9, 1e9, -3 * kP});
  EXPECT_NEAR(inside.sample.depth_m, 0.0, 1e-9 * kP);
  auto rig2 = with_droplet();
  EXPECT_GT(measure(rig2).sample.depth_m, 35 * kP);
}

TEST(VapourDepression, SteadyMeanIsTheTimeWeightedMeanOverTheSecondHalfOfTheExposure) {
  DepressionTrack t(1e-3);   // exposure ends at 1 ms: steady window [0.5, 1] ms
  t.add(0.4e-3, 0.4e-3, {90e-6, 1});    // start-up: outside the window (but the max)
  t.add(0.6e-3, 0.2e-3, {40e-6, 1});    // half of this step lies in the window
  t.add(1.0e-3, 0.4e-3, {60e-6, 1});
  t.add(1.2e-3, 0.2e-3, {0.0, 0});      // cool-down: outside
  EXPECT_NEAR(t.steady_mean_m(), (0.1e-3 * 40e-6 + 0.4e-3 * 60e-6) / 0.5e-3, 1e-18);
  EXPECT_EQ(t.max_m(), 90e-6);
  EXPECT_EQ(t.to_json()["steady_samples"], 2);
}
