#include "solver/sph/laser_heating.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace lpbf::sph {

namespace {
laser::RayGridOptions ray_options(const core::SimulationState& s) {
  laser::RayGridOptions o;
  o.capture_radius_m = s.config.spacing_m;
  const auto& l = s.scene.at("laser");
  if (!l.at("ray_pitch_m").is_null()) o.pitch_m = l.at("ray_pitch_m").get<double>();
  o.extent_radii = l.at("ray_extent_radii").get<double>();
  if (l.at("absorption").get<std::string>() == "fresnel") {
    o.absorption = laser::Absorption::fresnel;
    o.residual_fraction = l.at("residual_power_fraction").get<double>();
    o.max_hits = l.at("max_reflections").get<int>();
    o.normal = l.at("surface_normal").get<std::string>() == "sphere" ? laser::SurfaceNormal::sphere : laser::SurfaceNormal::sph;
    o.normal_smoothing_m = s.config.h_m();
  }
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
  // Beam centre at the middle of the step's on-time; power scaled by the on-fraction.
  const double t_mid = 0.5 * (std::max(t0, 0.0) + std::min(t1, path_.end_s()));
  const laser::Point2 centre = path_.position(t_mid);
  // Particles moved (melt flow, grains): re-hash, only around the beam (the frozen path's hash
  // from the constructor covers every centre).
  if (s.geometry_version != indexed_version_ || !tracer_.covers(centre)) {
    const auto& p = s.particles;
    tracer_.index_near(p.x_m.data(), p.y_m.data(), p.z_m.data(), p.n, centre, s.config.spacing_m);
    indexed_version_ = s.geometry_version;
  }
  const auto r = tracer_.deposit(centre, s.particles.power_W.data(), on / s.dt_s);
  s.active.activate_powered(s.particles.power_W.data());
  s.ledger.laser_absorbed_J += r.absorbed_W * s.dt_s;
  absorbed_J_ += r.absorbed_W * s.dt_s;
  incident_J_ += r.incident_W * s.dt_s;
  missed_J_ += r.missed_W * s.dt_s;
  if (tracer_.absorption() == laser::Absorption::fresnel) {
    reflected_out_J_ += r.reflected_out_W * s.dt_s;
    residual_J_ += r.residual_W * s.dt_s;
    hits_ += r.hits;
    rays_traced_ += r.rays;
    rays_hit_limited_ += r.rays_hit_limited;
    max_hits_of_a_ray_ = std::max(max_hits_of_a_ray_, r.max_hits_of_a_ray);
  }
}

nlohmann::json LaserHeatingModule::report() const {
  nlohmann::json j = {{"incident_J", incident_J_},
                      {"absorbed_J", absorbed_J_},
                      {"missed_J", missed_J_},
                      {"rays", tracer_.ray_count()},
                      {"exposure_s", path_.end_s()},
                      {"dt_bound_s", dt_bound_s_}};
  if (tracer_.absorption() == laser::Absorption::fresnel) {
    // The beam's own ledger: every joule of a ray ends absorbed, missed, reflected out or residual.
    const double booked = absorbed_J_ + missed_J_ + reflected_out_J_ + residual_J_;
    j["absorption"] = "fresnel";
    j["fresnel_epsilon"] = tracer_.fresnel_epsilon();
    j["reflected_out_J"] = reflected_out_J_;
    j["residual_J"] = residual_J_;
    j["effective_absorptivity"] = incident_J_ > 0.0 ? absorbed_J_ / incident_J_ : 0.0;
    j["ledger_error_rel"] = incident_J_ > 0.0 ? std::abs(booked - incident_J_) / incident_J_ : 0.0;
    j["hits_per_ray"] = rays_traced_ ? static_cast<double>(hits_) / static_cast<double>(rays_traced_) : 0.0;
    j["max_hits_of_a_ray"] = max_hits_of_a_ray_;
    j["rays_hit_limited"] = rays_hit_limited_;
  }
  return j;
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
  using K = core::KeyType;
  m.parameters = {
      {"laser.ray_extent_radii",
       {
          {"laser.absorption", K::String, "constant", {}, {}, false, {"constant", "fresnel"}, 0, "constant: each ray gives material.absorptivity of its power to the first particle it meets, the rest is lost; fresnel: A(angle) per hit (Cho & Na 2006, A(0) = material.absorptivity) with specular multiple reflection (physics.md 8)"},
          {"laser.residual_power_fraction", K::Number, 0.01, 0.0, 1.0, true, {}, 0, "fresnel: a ray is followed until its power is below this fraction of its initial power (the rest is booked as residual)"},
          {"laser.max_reflections", K::Integer, 50, 1.0, 65535.0, false, {}, 0, "fresnel: at most this many hits per ray (the rest is residual, counted in modules.laser.rays_hit_limited)"},
          {"laser.surface_normal", K::String, "sph", {}, {}, false, {"sph", "sphere"}, 0, "fresnel: normal at a hit: sph = colour gradient of the particle hit (exact on flat plates), sphere = its capture sphere at the entry point"},
       }},
  };
  return m;
}

}  // namespace lpbf::sph
