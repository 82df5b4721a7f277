#include "solver/run/geometry.hpp"

#include <cmath>
#include <fstream>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "solver/base/error.hpp"
#include "solver/core/lattice.hpp"
#include "solver/dem/bed_builder.hpp"
#include "solver/dem/discretise.hpp"
#include "solver/io/bed_file.hpp"
#include "solver/base/sha256.hpp"
#include "solver/core/kernels.hpp"
#include "solver/metrics/analytic_case.hpp"

namespace lpbf::core {

namespace {
std::size_t cells_along(double length, double p, const char* key) {
  const double n = length / p;
  const auto cells = static_cast<std::size_t>(std::llround(n));
  if (cells < 1) throw Error(fmt::format("scene: {} = {:g} m holds no lattice cell of numerics.spacing_m = {:g} m", key, length, p));
  return cells;
}

io::Bed load_bed(const nlohmann::json& scene, const std::filesystem::path& base_dir, nlohmann::json& provenance) {
  // rain/rake run the DEM here (what `lpbf bed` runs); campaigns pass a cached file instead.
  const dem::BedSettings settings = dem::bed_settings(scene, base_dir);
  io::Bed bed = dem::build_bed(settings).bed;
  provenance = {{"method", settings.method}, {"grains", bed.size()}, {"packing_fraction", bed.packing_fraction}};
  if (settings.method == "file") {
    std::ifstream in(settings.bed_file, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    provenance["file"] = std::filesystem::absolute(settings.bed_file).lexically_normal().string();
    provenance["file_sha256"] = sha256_hex(bytes);
  }
  return bed;
}
}  // namespace

double resolve_plate_grading(nlohmann::json& scene) {
  auto& depth = scene.at("domain").at("plate_graded_depth_m");
  if (!depth.is_string()) return 0.0;
  double et_depth_m = 0.0;
  try {
    const metrics::EagarTsaiInputs in = metrics::analytic_inputs(scene);
    et_depth_m = metrics::EagarTsai(in).melt_pool(MaterialSpec::from_scene(scene).solidus_K).depth_m;
  } catch (const std::exception& e) {
    throw Error(fmt::format("scene: domain.plate_graded_depth_m = \"auto\" needs the Eagar-Tsai pool of the laser "
                            "(laser.power_W, speed_m_per_s, spot_diameter_m): {}; set the depth in metres instead",
                            e.what()));
  }
  const RunConfig c = RunConfig::from_scene(scene);
  const double p = c.spacing_m;
  depth = std::ceil(2.0 * et_depth_m / p - 1e-9) * p;
  // A plate too thin (or a tile too odd) for one coarse layer below that depth stays uniform:
  // "auto" grades where it can, and never refuses a scene a uniform plate would run.
  try {
    (void)plate_layout(scene, c);
  } catch (const Error&) {
    depth = 0.0;
  }
  return et_depth_m;
}

SceneGeometry build_particles(const nlohmann::json& scene, const RunConfig& c, const Material& mat,
                              const std::filesystem::path& base_dir, ParticleStore& s) {
  const double p = c.spacing_m;
  SceneGeometry g;
  const std::size_t nx = cells_along(c.size_x_m, p, "domain.size_m[0]");
  const std::size_t ny = cells_along(c.size_y_m, p, "domain.size_m[1]");
  g.size_x_m = nx * p;
  g.size_y_m = ny * p;
  if (s.n != 0) throw std::logic_error("build_particles: the store must be empty");
  s.spacing_m = p;
  const double rho0 = mat.rho(c.initial_T_K);
  const PlateLayout layout = plate_layout(scene, c);
  const std::size_t nz = layout.layers.empty() ? 0 : static_cast<std::size_t>(std::llround(c.plate_thickness_m / p));
  g.z_bottom_m = -double(nz) * p;
  // Coarsest layer first: its particles are the sink faces (the bottom layer of a uniform plate).
  for (const PlateLayer& l : layout.layers) {
    LatticeBlock plate;
    plate.lo_m = {0.0, 0.0, l.z_lo_m};
    plate.cells = l.cells;
    plate.spacing_m = l.spacing_m;
    plate.density_kg_per_m3 = rho0;
    plate.grain = kPlateGrain;
    plate.flags = flag::plate;
    const std::size_t first = add_lattice_block(s, plate);
    if (first == 0)
      for (std::size_t i = 0; i < l.cells[0] * l.cells[1]; ++i) s.flags[i] |= flag::sink_face;
  }
  g.plate_particles = s.n;
  if (scene.contains("powder")) {
    const io::Bed bed = load_bed(scene, base_dir, g.bed_provenance);
    for (int a = 0; a < 2; ++a)
      if (std::abs(bed.domain_size_m[a] - (a ? c.size_y_m : c.size_x_m)) > 1e-9)
        throw Error(fmt::format("scene: the bed's tile is {:g} x {:g} m but domain.size_m is [{:g}, {:g}]",
                                bed.domain_size_m[0], bed.domain_size_m[1], c.size_x_m, c.size_y_m));
    const dem::ParticleCloud cloud = dem::discretise(bed, p);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      // Grains sitting on an unresolved plate: their lowest lattice layer is the sink face.
      const std::uint8_t f = (nz == 0 && cloud.z_m[i] < p) ? flag::sink_face : 0;
      s.x_m.push_back(cloud.x_m[i]);
      s.y_m.push_back(cloud.y_m[i]);
      s.z_m.push_back(cloud.z_m[i]);
      s.mass_kg.push_back(rho0 * cloud.volume_m3[i]);
      s.grain_id.push_back(cloud.grain[i]);
      s.flags.push_back(f);
    }
    s.n = s.x_m.size();
    s.resize_geometry_registry();
    g.grains = bed.size();
    g.z_surface_m = scene.at("powder").at("layer_thickness_m").get<double>();
  }
  if (s.n == 0) throw Error("scene: nothing to simulate: domain.plate_thickness_m = 0 and no [powder]");
  const neighbors::Positions pos{s.x_m.data(), s.y_m.data(), s.z_m.data(), s.n};
  g.box = neighbors::bounding_box(pos, p);
  if (c.periodic_sides)
    for (int a = 0; a < 2; ++a) {
      g.box.lo[a] = 0.0;
      g.box.hi[a] = a ? g.size_y_m : g.size_x_m;
      g.box.periodic[a] = true;
    }
  // Cell order (cells of the kernel support) so a particle's neighbours are near it in memory.
  s.permute(neighbors::cell_order(pos, sph::kKernelSupport * c.h_m(), g.box));
  return g;
}

}  // namespace lpbf::core
