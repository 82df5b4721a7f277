#pragma once
// The `plate_sink` module: the build plate below the SPH-resolved part, as a semi-infinite
// conductor (physics.md 7; the reference paper's "heat conduction sink boundary condition")
// under every particle of the bottom layer (flag::sink_face), whose face temperature is that
// particle's T (the semi-infinite body begins at the bottom layer's centres, where the
// particle's value lives). The flux follows the face's whole temperature HISTORY by Duhamel
// superposition, not the constant-surface-temperature shortcut:
//
//   with the face temperature piecewise constant between steps (jumps d_j at step times t_j),
//   q(t) = k/sqrt(pi alpha) sum_j d_j / sqrt(t - t_j)        (T_ref: far-field plate temperature)
//
// and the energy leaving a face of area A over [t_n, t_n + dt] is integrated exactly:
// the newest jump contributes 2 d_n sqrt(dt); older jumps use 1/sqrt(t) ~ sum_i c_i exp(-s_i t)
// (a sum of exponentials, InverseSqrtSum), whose terms are updated recursively, so the cost is
// O(terms) per face per step with no stored history. Energy is booked as plate_J.
//
// domain.plate_bottom = "fixed" instead holds the bottom layer at domain.plate_T_K (Dirichlet);
// the energy it absorbs is booked as plate_J too. Plate properties: the material at plate_T_K.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "solver/core/module.hpp"

namespace lpbf::sph {

// 1/sqrt(t) ~= sum_i c_i exp(-s_i t) for t in [t_min, t_max]: the trapezoidal rule, step du, on
// t^(-1/2) = pi^(-1/2) int exp(u/2 - e^u t) du (s = e^u), truncated where the tails are below
// ~2e-5 relative. du = 0.75 keeps the quadrature error near 1e-6.
class InverseSqrtSum {
 public:
  InverseSqrtSum(double t_min_s, double t_max_s, double du = 0.75);
  double operator()(double t_s) const;
  std::size_t terms() const { return c_.size(); }
  const std::vector<double>& c() const { return c_; }
  const std::vector<double>& s() const { return s_; }
  double t_min_s() const { return t_min_; }
  double t_max_s() const { return t_max_; }

 private:
  std::vector<double> c_, s_;
  double t_min_, t_max_;
};

// Duhamel history of many faces of one semi-infinite conductor (k, rho c), far field at T_ref.
class DuhamelFaces {
 public:
  DuhamelFaces(std::size_t faces, double k_W_per_mK, double rho_c_J_per_m3K, double T_ref_K, InverseSqrtSum kernel);
  // Energy per unit area [J/m^2] leaving face f over the next dt_s, its temperature being T_K now
  // (a jump from its last value); advances the face's history to the end of the step.
  // prepare(dt) must have been called for this dt.
  void prepare(double dt_s);
  double step(std::size_t f, double T_K);
  std::size_t faces() const { return T_last_.size(); }
  std::size_t bytes() const { return (Y_.size() + T_last_.size()) * sizeof(double); }
  const InverseSqrtSum& kernel() const { return kernel_; }

 private:
  InverseSqrtSum kernel_;
  std::size_t M_;
  double gain_;                         // k / sqrt(pi alpha) = sqrt(k rho c / pi)
  double T_ref_;
  std::vector<double> Y_, T_last_;      // Y[f * M + i]
  double dt_ = -1.0, two_sqrt_dt_ = 0.0;
  std::vector<double> decay_, weight_;  // exp(-s dt), c (1 - exp(-s dt)) / s
};

class PlateSinkModule final : public core::Module {
 public:
  explicit PlateSinkModule(core::SimulationState& s);
  double stable_dt_s(const core::SimulationState& s) const override;
  void seed_active(core::SimulationState& s) override;
  void add_power(core::SimulationState& s) override;
  nlohmann::json report() const override;
  std::size_t faces() const { return face_particle_.size(); }

 private:
  bool fixed_;
  std::vector<std::uint32_t> face_particle_;
  std::vector<double> face_area_m2_;
  std::unique_ptr<DuhamelFaces> history_;
  double dt_bound_s_;
  double T_plate_K_;
};

std::unique_ptr<core::Module> make_plate_sink(core::SimulationState& s);

// The module's registration: name, fields, needs, parameters (solver/run/module_table.cpp lists it).
core::ModuleSpec plate_sink_module();

}  // namespace lpbf::sph
