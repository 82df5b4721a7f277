#include "solver/core/active_set.hpp"

#include <algorithm>
#include <numeric>

namespace lpbf::core {

void ActiveSet::reset_all(std::size_t n) {
  tracking_ = false;
  pairs_ = nullptr;
  state_.assign(n, kHot);
  list_.resize(n);
  std::iota(list_.begin(), list_.end(), 0u);
  sorted_size_ = n;
}

void ActiveSet::reset_tracking(std::size_t n, const neighbors::PairList* pairs, double T_ref_K, double threshold_K) {
  tracking_ = true;
  pairs_ = pairs;
  T_ref_ = T_ref_K;
  threshold_ = threshold_K;
  state_.assign(n, kOutside);
  list_.clear();
  list_.reserve(n);   // the set never outgrows n: no allocation in the time loop
  sorted_size_ = 0;
}

void ActiveSet::join(std::uint32_t i) {
  if (state_[i] != kOutside) return;
  state_[i] = kMember;
  list_.push_back(i);
}

void ActiveSet::activate(std::uint32_t i) {
  if (!tracking_ || state_[i] == kHot) return;
  join(i);
  state_[i] = kHot;
  for (std::size_t j = pairs_->row_start[i]; j < pairs_->ends()[i]; ++j) join(pairs_->col[j]);
}

void ActiveSet::set_pairs(const neighbors::PairList* pairs) {
  pairs_ = pairs;
  // Once every particle is a member no new pair can add one (the late part of a long run).
  if (!tracking_ || list_.size() == state_.size()) return;
  const std::size_t members = list_.size();
  for (std::size_t m = 0; m < members; ++m) {
    const std::uint32_t i = list_[m];
    if (state_[i] != kHot) continue;
    for (std::size_t j = pairs_->row_start[i]; j < pairs_->ends()[i]; ++j) join(pairs_->col[j]);
  }
}

void ActiveSet::note_new_pairs(const std::uint32_t* rows, std::size_t nrows) {
  if (!tracking_ || list_.size() == state_.size()) return;
  for (std::size_t k = 0; k < nrows; ++k) {
    const std::uint32_t i = rows[k];
    const std::size_t j0 = pairs_->row_start[i], j1 = pairs_->ends()[i];
    if (state_[i] == kHot) {
      for (std::size_t j = j0; j < j1; ++j) join(pairs_->col[j]);
    } else {
      for (std::size_t j = j0; j < j1; ++j)
        if (state_[pairs_->col[j]] == kHot) {
          join(i);
          break;
        }
    }
  }
}

void ActiveSet::activate_powered(const double* power_W) {
  if (!tracking_) return;
  const std::size_t n = state_.size();
  for (std::size_t i = 0; i < n; ++i)
    if (state_[i] == kOutside && power_W[i] != 0.0) activate(static_cast<std::uint32_t>(i));
}

void ActiveSet::activate_pending() {
  if (!tracking_) return;
  const std::size_t members = list_.size();   // members added below are not pending
  for (std::size_t m = 0; m < members; ++m) {
    const std::uint32_t i = list_[m];
    if (state_[i] == kPending) {
      state_[i] = kMember;
      activate(i);
    }
  }
}

void ActiveSet::sort_if_grown() {
  if (!tracking_ || list_.size() < sorted_size_ + sorted_size_ / 4 + 64) return;
  std::sort(list_.begin(), list_.end());
  sorted_size_ = list_.size();
}

}  // namespace lpbf::core
