// fields.h5 / fields.xdmf: values read back through the HDF5 API bit for bit, and an XDMF file that
// is well-formed XML (xmllint) whose every DataItem names an existing dataset of the stated shape.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <vector>

#include "solver/base/error.hpp"
#include "solver/run/simulation.hpp"
#include "solver/io/scene.hpp"
#include "solver/io/snapshot_writer.hpp"
#include "tests/support/scenes.hpp"

using lpbf::io::SnapshotFields;
using lpbf::io::SnapshotWriter;
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("lpbf_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

// Dataset shape and contents (as double, or as int32 for integer sets).
struct Read {
  std::vector<hsize_t> dims;
  std::vector<double> f64;
  std::vector<std::int32_t> i32;
};

Read read_dataset(hid_t file, const std::string& path) {
  Read r;
  const hid_t set = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  EXPECT_GE(set, 0) << path;
  if (set < 0) return r;
  const hid_t space = H5Dget_space(set);
  r.dims.resize(H5Sget_simple_extent_ndims(space));
  H5Sget_simple_extent_dims(space, r.dims.data(), nullptr);
  hsize_t count = 1;
  for (auto d : r.dims) count *= d;
  const hid_t type = H5Dget_type(set);
  if (H5Tget_class(type) == H5T_INTEGER) {
    r.i32.resize(count);
    H5Dread(set, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, r.i32.data());
  } else {
    r.f64.resize(count);
    H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, r.f64.data());
  }
  H5Tclose(type);
  H5Sclose(space);
  H5Dclose(set);
  return r;
}

double read_time(hid_t file, const std::string& group) {
  double t = -1;
  const hid_t attr = H5Aopen_by_name(file, group.c_str(), "time_s", H5P_DEFAULT, H5P_DEFAULT);
  EXPECT_GE(attr, 0);
  H5Aread(attr, H5T_NATIVE_DOUBLE, &t);
  H5Aclose(attr);
  return t;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST(SnapshotWriter, RoundTripThroughHdf5AndXdmf) {
  const fs::path dir = fresh_dir("snap");
  const std::size_t n = 1000;
  std::vector<double> x(n), y(n), z(n), T(n), fl(n), b(n), ms(n), wid(n), gb(n), q(n);
  std::vector<std::int32_t> grain(n);
  for (std::size_t a = 0; a < n; ++a) {
    x[a] = 1e-6 * a;
    y[a] = -2e-6 * a;
    z[a] = 0.1 / (a + 1.0);
    T[a] = 300.0 + 1.2345678901234567 * a;
    fl[a] = a % 2;
    b[a] = 0.25;
    ms[a] = 0.5;
    wid[a] = 0.125;
    gb[a] = 0.125;
    q[a] = 1e-3 * a;
    grain[a] = static_cast<std::int32_t>(a / 7) - 3;
  }
  {
    SnapshotWriter w(dir);
    SnapshotFields f;
    f.n = n;
    f.x_m = x.data();
    f.y_m = y.data();
    f.z_m = z.data();
    f.T_K = T.data();
    f.liquid_fraction = fl.data();
    f.beta = b.data();
    f.alpha_ms = ms.data();
    f.alpha_wid = wid.data();
    f.alpha_gb = gb.data();
    f.grain_id = grain.data();
    f.extra = {{"laser_W", q.data()}};
    w.write(1e-3, f);
    // The second snapshot has fewer fields (no kinetics ran) and fewer particles.
    SnapshotFields g;
    g.n = n / 2;
    g.x_m = x.data();
    g.y_m = y.data();
    g.z_m = z.data();
    g.T_K = T.data();
    w.write(4e-3, g);
    EXPECT_EQ(w.snapshots(), 2u);
    EXPECT_THROW(w.write(4e-3, g), lpbf::Error);   // time must increase
    g.extra = {{"bad name", q.data()}};
    EXPECT_THROW(w.write(5e-3, g), lpbf::Error);
  }
  const hid_t file = H5Fopen((dir / "fields.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  EXPECT_EQ(read_time(file, "/snapshot_0000"), 1e-3);
  EXPECT_EQ(read_time(file, "/snapshot_0001"), 4e-3);
  const Read pos = read_dataset(file, "/snapshot_0000/positions");
  ASSERT_EQ(pos.dims, (std::vector<hsize_t>{n, 3}));
  for (std::size_t a = 0; a < n; ++a) {
    EXPECT_EQ(pos.f64[3 * a], x[a]);
    EXPECT_EQ(pos.f64[3 * a + 1], y[a]);
    EXPECT_EQ(pos.f64[3 * a + 2], z[a]);
  }
  EXPECT_EQ(read_dataset(file, "/snapshot_0000/T_K").f64, T);
  EXPECT_EQ(read_dataset(file, "/snapshot_0000/alpha_wid").f64, wid);
  EXPECT_EQ(read_dataset(file, "/snapshot_0000/laser_W").f64, q);
  EXPECT_EQ(read_dataset(file, "/snapshot_0000/grain_id").i32, grain);
  EXPECT_EQ(read_dataset(file, "/snapshot_0001/T_K").dims, (std::vector<hsize_t>{n / 2}));
  EXPECT_LE(H5Lexists(file, "/snapshot_0001/beta", H5P_DEFAULT), 0);   // not written: not allocated

  // XDMF: well-formed, a temporal collection of two Polyvertex grids, every reference resolvable
  // with the declared dimensions.
  const fs::path xdmf = dir / "fields.xdmf";
  ASSERT_TRUE(fs::exists(xdmf));
  const std::string cmd = "xmllint --noout '" + xdmf.string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "xmllint rejected " << xdmf;
  const std::string text = slurp(xdmf);
  EXPECT_NE(text.find("CollectionType=\"Temporal\""), std::string::npos);
  EXPECT_NE(text.find("<Time Value=\"0.001\"/>"), std::string::npos);
  EXPECT_NE(text.find("<Time Value=\"0.0040000000000000001\"/>"), std::string::npos);
  const std::regex item(R"re(<DataItem Dimensions="([0-9 ]+)"[^>]*>fields\.h5:([^<]+)</DataItem>)re");
  int items = 0;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), item); it != std::sregex_iterator(); ++it, ++items) {
    const std::string path = (*it)[2];
    ASSERT_GT(H5Lexists(file, path.c_str(), H5P_DEFAULT), 0) << path;
    std::stringstream dims_text((*it)[1]);
    std::vector<hsize_t> dims;
    for (hsize_t d; dims_text >> d;) dims.push_back(d);
    EXPECT_EQ(read_dataset(file, path).dims, dims) << path;
  }
  EXPECT_EQ(items, (1 + 6 + 1 + 1) + (1 + 1));   // positions, 6 scalars, grain_id, laser_W; positions, T
  H5Fclose(file);
  fs::remove_all(dir);
}

TEST(SnapshotWriter, UnwritableDirectoryIsAClearError) {
  try {
    SnapshotWriter w("/proc/lpbf_cannot_exist");
    FAIL();
  } catch (const lpbf::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/proc/lpbf_cannot_exist"), std::string::npos) << e.what();
  }
}

// The renders (scripts/plot_seed.py) read the per-particle cooling rates from the snapshot; they
// must be the very values the summary's statistics run over, not a second computation.
TEST(SnapshotWriter, SolveSnapshotsCarryTheCoolingRatesTheSummaryReports) {
  const fs::path dir = fresh_dir("solve_snap");
  const double end_s = 0.14e-3 / 0.6 + 0.15e-3;
  const auto text = lpbf::test::PlateScene{.snapshots_s = fmt::format("[{}]", end_s),
                                           .physics = R"(["conduction", "phase_change", "radiation", "plate_sink"])"}
                        .toml();
  lpbf::core::Simulation sim(lpbf::io::load_scene_string(text, "t.toml", {}));
  const auto summary = sim.run({.out_dir = dir});
  ASSERT_EQ(summary["status"], "ok");
  const hid_t file = H5Fopen((dir / "fields.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const auto peak = read_dataset(file, "/snapshot_0000/peak_T_K").f64;
  const auto rate = read_dataset(file, "/snapshot_0000/cooling_rate_solidification_K_per_s").f64;
  H5Fclose(file);
  ASSERT_EQ(rate.size(), peak.size());
  const auto& block = summary["cooling_rate_K_per_s"]["at_solidification"];
  std::vector<double> melted_rates;
  std::size_t unmelted_with_rate = 0;
  for (std::size_t i = 0; i < rate.size(); ++i) {
    if (peak[i] >= 1878.0 && std::isfinite(rate[i])) melted_rates.push_back(rate[i]);
    if (peak[i] < 1878.0 && std::isfinite(rate[i])) ++unmelted_with_rate;
  }
  EXPECT_EQ(unmelted_with_rate, 0u);   // a rate at the solidus needs the particle to have melted
  ASSERT_GT(melted_rates.size(), 10u);
  EXPECT_EQ(melted_rates.size(), block["count"].get<std::size_t>());
  std::sort(melted_rates.begin(), melted_rates.end());
  EXPECT_DOUBLE_EQ(melted_rates.back(), block["max"].get<double>());
  fs::remove_all(dir);
}
