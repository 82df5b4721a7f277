#include "solver/core/particles.hpp"

#include <array>
#include <stdexcept>

namespace lpbf::core {

std::string_view field_name(Field f) {
  static constexpr std::array<std::string_view, static_cast<std::size_t>(Field::count)> names = {
      "H_J_per_kg", "T_K", "T_prev_K", "k_W_per_mK", "volume_m3", "power_W", "liquid_fraction", "velocity_m_per_s", "force_N"};
  return names.at(static_cast<std::size_t>(f));
}

void ParticleStore::register_geometry() {
  const std::size_t d = n * sizeof(double);
  registry.record("position_m", "geometry", 3 * d, [this](const auto& o) {
    permute_vector(x_m, o);
    permute_vector(y_m, o);
    permute_vector(z_m, o);
  });
  registry.record("mass_kg", "geometry", d, [this](const auto& o) { permute_vector(mass_kg, o); });
  registry.record("grain_id", "geometry", n * sizeof(std::int32_t), [this](const auto& o) { permute_vector(grain_id, o); });
  registry.record("flags", "geometry", n, [this](const auto& o) { permute_vector(flags, o); });
}

void ParticleStore::resize_geometry(std::size_t n_particles, double spacing) {
  n = n_particles;
  spacing_m = spacing;
  x_m.assign(n, 0.0);
  y_m.assign(n, 0.0);
  z_m.assign(n, 0.0);
  mass_kg.assign(n, 0.0);
  grain_id.assign(n, kPlateGrain);
  flags.assign(n, 0);
  register_geometry();
}

void ParticleStore::add(double x, double y, double z, double mass, std::int32_t grain, std::uint8_t flags_bits) {
  x_m.push_back(x);
  y_m.push_back(y);
  z_m.push_back(z);
  mass_kg.push_back(mass);
  grain_id.push_back(grain);
  flags.push_back(flags_bits);
  ++n;
  register_geometry();
}

namespace {
std::vector<double>* field_vector(ParticleStore& s, Field f) {
  switch (f) {
    case Field::enthalpy: return &s.H_J_per_kg;
    case Field::temperature: return &s.T_K;
    case Field::temperature_prev: return &s.T_prev_K;
    case Field::conductivity: return &s.k_W_per_mK;
    case Field::volume: return &s.volume_m3;
    case Field::power: return &s.power_W;
    case Field::liquid_fraction: return &s.liquid_fraction;
    case Field::velocity: return &s.vx_m_per_s;
    case Field::force: return &s.fx_N;
    case Field::count: break;
  }
  throw std::logic_error("ParticleStore: bad field");
}
}  // namespace

bool ParticleStore::has(Field f) const { return registry.has(field_name(f)); }

void ParticleStore::require(Field f, std::string_view owner, double fill) {
  const auto name = field_name(f);
  if (registry.has(name)) {
    registry.record(name, owner, registry.find(name)->bytes);
    return;
  }
  if (f == Field::velocity || f == Field::force) {
    const bool vel = f == Field::velocity;
    std::vector<double>* c[3] = {vel ? &vx_m_per_s : &fx_N, vel ? &vy_m_per_s : &fy_N, vel ? &vz_m_per_s : &fz_N};
    for (auto* v : c) v->assign(n, fill);
    registry.record(name, owner, 3 * n * sizeof(double), [c](const auto& o) {
      for (auto* v : c) permute_vector(*v, o);
    });
    return;
  }
  auto* v = field_vector(*this, f);
  v->assign(n, fill);
  registry.record(name, owner, n * sizeof(double), [v](const auto& o) { permute_vector(*v, o); });
}

void ParticleStore::permute(const std::vector<std::uint32_t>& order) {
  if (order.size() != n) throw std::logic_error("ParticleStore::permute: order has the wrong length");
  registry.permute(order);
}

}  // namespace lpbf::core
