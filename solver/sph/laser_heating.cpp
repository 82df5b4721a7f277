#include "solver/sph/laser_heating.hpp"

#include <algorithm>

namespace lpbf::sph {

namespace {
laser::RayGridOptions ray_options(const core::SimulationState& s) {
  laser::RayGridOptions o;
  o.capture_radius_m = s.config.spacing_m;
  const auto& l = s.scene.at("laser");
  if (!l.at("ray_pitch_m").is_null()) o.pitch_m = l.at("ray_pitch_m").get<double>();
  o.extent_radii = l.at("ray_extent_radii").get<double>();
  return o;
}
}  // namespace

LaserHeatingModule::LaserHeatingModule(core::SimulationState& s)
    : path_(laser::ScanPath::from_scene(s.scene)), tracer_(laser::Beam::from_scene(s.scene), ray_options(s)) {
  const auto& p = s.particles;
  tracer_.index(p.x_m.data(), p.y_m.data(), p.z_m.data(), p.n);
  dt_bound_s_ = s.config.laser_step_fraction * s.config.spacing_m / path_.speed_m_per_s();
}

double LaserHeatingModule::stable_dt_s(const core::SimulationState& s) const {
  return s.t_s < path_.end_s() ? dt_bound_s_ : std::numeric_limits<double>::infinity();
}

void LaserHeatingModule::add_power(core::SimulationState& s) {
  const double t0 = s.t_s, t1 = s.t_s + s.dt_s;
  const double on = path_.on_time_s(t0, t1);
  if (on <= 0.0 || tracer_.beam().power_W <= 0.0) return;
  if (s.geometry_version != indexed_version_) {   // particles moved (melt flow, grains)
    const auto& p = s.particles;
    tracer_.index(p.x_m.data(), p.y_m.data(), p.z_m.data(), p.n);
    indexed_version_ = s.geometry_version;
  }
  // Beam centre at the middle of the step's on-time; power scaled by the on-fraction.
  const double t_mid = 0.5 * (std::max(t0, 0.0) + std::min(t1, path_.end_s()));
  const auto r = tracer_.deposit(path_.position(t_mid), s.particles.power_W.data(), on / s.dt_s);
  s.active.activate_powered(s.particles.power_W.data());
  s.ledger.laser_absorbed_J += r.absorbed_W * s.dt_s;
  absorbed_J_ += r.absorbed_W * s.dt_s;
  incident_J_ += r.incident_W * s.dt_s;
  missed_J_ += r.missed_W * s.dt_s;
}

nlohmann::json LaserHeatingModule::report() const {
  return {{"incident_J", incident_J_},
          {"absorbed_J", absorbed_J_},
          {"missed_J", missed_J_},
          {"rays", tracer_.ray_count()},
          {"exposure_s", path_.end_s()},
          {"dt_bound_s", dt_bound_s_}};
}

std::unique_ptr<core::Module> make_laser_heating(core::SimulationState& s) {
  return std::make_unique<LaserHeatingModule>(s);
}

core::ModuleSpec laser_module() {
  core::ModuleSpec m{"laser",
                     "ray-traced Gaussian beam along the scan path (heat source)",
                     {core::Field::power, core::Field::temperature},
                     {},
                     false,
                     "conduction",
                     false,
                     &make_laser_heating};
  return m;
}

}  // namespace lpbf::sph
