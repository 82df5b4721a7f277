#pragma once
// Work follows the heat: the particles a step updates. A particle is HOT once its temperature
// has left the reference state (|T - T_ref| > threshold) or a source gave it power; the ACTIVE
// set is every hot particle and every neighbour of one. Particles outside it are never
// updated, so they keep T_ref exactly; every module is zero at the reference state (the
// modules seed the set where that is not so, e.g. radiation when T_ref != T_ambient), so a
// pair (active a, inactive b) only misses heat exchanged between two particles that are both
// within `threshold` of T_ref: the result differs from a full update by O(threshold)
// (tests/solver/core). The set only grows; it is re-sorted for memory locality
// when it has grown by a quarter. Disabled, it lists every particle.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "solver/neighbors/cell_list.hpp"

namespace lpbf::core {

class ActiveSet {
 public:
  // Every particle, always (numerics.active_set = false).
  void reset_all(std::size_t n);
  // Start empty; `pairs` gives the neighbours a hot particle activates (kept by pointer).
  void reset_tracking(std::size_t n, const neighbors::PairList* pairs, double T_ref_K, double threshold_K);
  // New neighbour lists (moving geometry): the neighbours of every hot particle join.
  void set_pairs(const neighbors::PairList* pairs);
  // The same pairs object changed only in the rows `rows` and in their mirrors (a partial Verlet
  // update): every new pair has a listed end, so only those rows are walked.
  void note_new_pairs(const std::uint32_t* rows, std::size_t nrows);

  bool tracking() const { return tracking_; }
  const std::uint32_t* rows() const { return list_.data(); }
  std::size_t size() const { return list_.size(); }
  bool contains(std::uint32_t i) const { return !tracking_ || state_[i] != kOutside; }
  double T_ref_K() const { return T_ref_; }
  double threshold_K() const { return threshold_; }

  // Mark i hot: i and its neighbours join the set.
  void activate(std::uint32_t i);
  // Particles outside the set that received power (a source) become hot.
  void activate_powered(const double* power_W);
  // Per-particle flags the enthalpy update writes: pending() != nullptr while tracking;
  // flag_pending(i) marks a member whose temperature left the reference band.
  std::uint8_t* pending_flags() { return tracking_ ? state_.data() : nullptr; }
  static constexpr std::uint8_t kOutside = 0, kMember = 1, kPending = 2, kHot = 3;
  // Activate every member flagged pending (after the enthalpy update).
  void activate_pending();
  // Keep rows in index order for streaming (cheap; results do not depend on row order).
  void sort_if_grown();

 private:
  void join(std::uint32_t i);
  bool tracking_ = false;
  const neighbors::PairList* pairs_ = nullptr;
  double T_ref_ = 0.0, threshold_ = 0.0;
  std::vector<std::uint8_t> state_;
  std::vector<std::uint32_t> list_;
  std::size_t sorted_size_ = 0;
};

}  // namespace lpbf::core
