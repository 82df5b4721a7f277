#include "solver/dem/bed_builder.hpp"

#include <chrono>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "solver/base/error.hpp"
#include "solver/dem/bed_stats.hpp"

namespace lpbf::dem {

namespace {
double num(const nlohmann::json& t, const char* key) { return t.at(key).get<double>(); }
}  // namespace

BedSettings bed_settings(const nlohmann::json& scene, const std::filesystem::path& base_dir) {
  if (!scene.contains("powder"))
    throw Error("scene: no [powder] table, so there is no bed to make (add [powder] with the grain population)");
  const auto& p = scene.at("powder");
  BedSettings s;
  s.method = p.at("method").get<std::string>();
  RainSpec& r = s.rain;
  r.powder.diameter_min_m = p.at("diameter_m")[0].get<double>();
  r.powder.diameter_max_m = p.at("diameter_m")[1].get<double>();
  r.powder.shape_min = p.at("shape_m")[0].get<double>();
  r.powder.shape_max = p.at("shape_m")[1].get<double>();
  r.powder.aspect_min = p.at("aspect")[0].get<double>();
  r.powder.aspect_max = p.at("aspect")[1].get<double>();
  r.layer_height_m = num(p, "layer_thickness_m");
  r.seed = static_cast<std::uint64_t>(p.at("seed").get<long long>());
  r.law.friction = num(p, "friction");
  r.law.rolling_friction = num(p, "rolling_friction");
  r.law.cohesion_J_per_m3 = num(p, "cohesion_J_per_m3");
  r.law.clamp_tension = true;
  r.law.damping_ratio = damping_ratio_for_restitution(num(p, "restitution"), true);
  r.law.stiffness_N_per_m = p.at("stiffness_N_per_m").is_null() ? 0.0 : num(p, "stiffness_N_per_m");
  r.max_overlap_rel = num(p, "max_overlap_rel");
  r.steps_per_contact = num(p, "steps_per_contact");
  r.settle.kinetic_energy_rel = num(p, "settle_kinetic_energy_rel");
  r.settle.max_time_s = num(p, "settle_max_s");
  const auto& rho = scene.at("material").at("density_kg_per_m3");
  r.density_kg_per_m3 = rho.is_null() ? kTi64RoomDensity_kg_per_m3 : rho.get<double>();
  const auto& size = scene.at("domain").at("size_m");
  const bool periodic = scene.at("domain").at("sides").get<std::string>() == "periodic";
  r.domain.x = {0, size[0].get<double>(), periodic};
  r.domain.y = {0, size[1].get<double>(), periodic};
  r.domain.plate_z = 0;

  RakeSpec& k = s.rake;
  k.recoater = p.at("recoater").get<std::string>();
  k.speed_m_per_s = num(p, "rake_speed_m_per_s");
  k.spacing_m = num(p, "rake_spacing_m");
  k.tooth_width_m = num(p, "rake_tooth_width_m");
  k.tooth_gap_m = num(p, "rake_tooth_gap_m");
  k.thickness_m = num(p, "rake_thickness_m");
  k.heap_factor = num(p, "rake_heap_factor");

  s.bed_file = p.at("bed_file").get<std::string>();
  if (s.method == "file") {
    if (s.bed_file.empty()) throw Error("scene: powder.method = \"file\" needs powder.bed_file");
    if (s.bed_file.is_relative()) s.bed_file = base_dir / s.bed_file;
  }
  return s;
}

void fill_bed_stats(io::Bed& bed) {
  bed.packing_fraction = layer_packing_fraction(bed);
  bed.max_overlap_rel = max_overlap_rel(bed);
}

BedResult build_bed(const BedSettings& s) {
  const auto t0 = std::chrono::steady_clock::now();
  BedResult out;
  if (s.method == "file") {
    out.bed = io::read_bed(s.bed_file);
    fill_bed_stats(out.bed);  // recomputed: the file's own numbers are not trusted blindly
  } else if (s.method == "rain" || s.method == "rake") {
    const World w = s.method == "rain" ? rain(s.rain, out.report) : rake(s.rain, s.rake, out.report);
    out.bed = w.to_bed();
    out.bed.domain_size_m = {s.rain.domain.x.length(), s.rain.domain.y.length()};
    out.bed.periodic_sides = s.rain.domain.x.periodic && s.rain.domain.y.periodic;
    out.bed.layer_height_m = s.rain.layer_height_m;
    out.bed.seed = static_cast<std::int64_t>(s.rain.seed);
    out.bed.method = s.method;
    fill_bed_stats(out.bed);
  } else {
    throw Error(fmt::format("scene: powder.method = \"{}\": expected rain, rake or file", s.method));
  }
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace lpbf::dem
