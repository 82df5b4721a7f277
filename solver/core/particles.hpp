#pragma once
// The SPH particle store: structure of arrays, one entry per particle, SI units.
// Geometry (position, mass, grain id, flags) always exists; every other array is allocated
// only when a module asks for it (require), and is recorded in the FieldRegistry so tests and
// summaries can see exactly what a scene allocated. Hot loops take the raw pointers once per
// step; nothing here is called per particle.
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "solver/core/field_registry.hpp"

namespace lpbf::core {

enum class Field : std::uint8_t {
  enthalpy,          // specific enthalpy H [J/kg] (reference: H(298 K) = 0)
  temperature,       // T [K], recovered from H
  temperature_prev,  // T at the start of the step (kinetics, cooling rates)
  conductivity,      // k(T) [W/(m K)], refreshed with T
  volume,            // m / rho(T) [m^3], refreshed with T
  power,             // heating power accumulated this step [W] (sources add, the integrator consumes)
  liquid_fraction,   // f_l in [0, 1] (phase_change)
  velocity,          // (vx, vy, vz) [m/s] (moving particles)
  force,             // (fx, fy, fz) [N] applied this step by a source (recoil) or by the flow on a
                     // moving solid; the module that moves the particle consumes and resets it
  count
};
std::string_view field_name(Field f);

// Particle flag bits.
namespace flag {
inline constexpr std::uint8_t plate = 1u << 0;        // belongs to the SPH-resolved build plate
inline constexpr std::uint8_t fixed_T = 1u << 1;      // Dirichlet particle: H never changes; power it receives is booked
inline constexpr std::uint8_t sink_face = 1u << 2;    // bottom layer touching the semi-infinite plate below
}  // namespace flag

// Grain id of particles that belong to the build plate (not to a powder grain).
inline constexpr std::int32_t kPlateGrain = -1;
// Grain id of liquid and mushy particles that flow (melt_flow): they belong to no rigid body,
// and conduct with every neighbour within the kernel support, whatever its grain.
inline constexpr std::int32_t kLiquidGrain = -2;
// Grain id of what left the resolved domain (melt by melt_flow, whole bodies by grain_contact):
// parked where it left, it flows, moves, melts and touches nothing again (no wall of the melt, no
// contact of a grain, no conduction).
inline constexpr std::int32_t kDepartedGrain = -3;

struct ParticleStore {
  // The registry's permute callbacks point into this object: it never moves.
  ParticleStore() = default;
  ParticleStore(const ParticleStore&) = delete;
  ParticleStore& operator=(const ParticleStore&) = delete;

  std::size_t n = 0;
  double spacing_m = 0.0;   // lattice spacing p the particles were laid out at

  // geometry (always)
  std::vector<double> x_m, y_m, z_m;
  std::vector<double> mass_kg;
  std::vector<std::int32_t> grain_id;
  std::vector<std::uint8_t> flags;

  // allocated on demand
  std::vector<double> H_J_per_kg, T_K, T_prev_K, k_W_per_mK, volume_m3, power_W, liquid_fraction;
  std::vector<double> vx_m_per_s, vy_m_per_s, vz_m_per_s;
  std::vector<double> fx_N, fy_N, fz_N;

  FieldRegistry registry;

  // Start a store of n particles: allocates and registers the geometry arrays (zeroed).
  void resize_geometry(std::size_t n_particles, double spacing);
  // Append one particle (geometry only; call before any require()).
  void add(double x, double y, double z, double mass, std::int32_t grain, std::uint8_t flags_bits = 0);
  // Re-record the geometry arrays' sizes after they were appended to directly.
  void resize_geometry_registry() { register_geometry(); }
  // Allocate field f (filled with `fill`) on behalf of `owner` unless it exists (then only the owner is added).
  void require(Field f, std::string_view owner, double fill = 0.0);
  bool has(Field f) const;
  // Reorder every registered array (geometry, fields, module state): new i <- old order[i].
  void permute(const std::vector<std::uint32_t>& order);

 private:
  void register_geometry();
};

}  // namespace lpbf::core
