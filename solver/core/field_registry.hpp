#pragma once
// Which per-particle fields exist in a run, who allocated them and how many bytes they take.
// Every per-particle array is allocated through this registry: core fields by
// ParticleStore::require, module-owned state (phase fractions, sink history, ...) by record().
// So a test can prove that a scene without a module allocates none of its fields, and a
// re-sort of the particles (cell order) reaches every array through the permute callbacks.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace lpbf::core {

class FieldRegistry {
 public:
  // Reorder one array: new index i takes the old entry order[i].
  using Permute = std::function<void(const std::vector<std::uint32_t>& order)>;

  struct Entry {
    std::string name;    // "T_K", "kinetics.beta", "plate_sink.history", ...
    std::string owner;   // module (or "geometry") that asked for it
    std::size_t bytes;
    Permute permute;     // empty: the array does not follow particle order (not per particle)
  };

  // Record (or update the size of) a field. Names are unique; a second record of the same
  // name by another owner keeps the first owner and adds the new one after a comma.
  void record(std::string_view name, std::string_view owner, std::size_t bytes, Permute permute = {});
  void forget(std::string_view name);

  bool has(std::string_view name) const { return find(name) != nullptr; }
  const Entry* find(std::string_view name) const;
  // True when any field's owner list names `owner`.
  bool owns_any(std::string_view owner) const;
  std::size_t total_bytes() const;
  const std::vector<Entry>& entries() const { return entries_; }

  // Apply a particle reordering to every registered per-particle array.
  void permute(const std::vector<std::uint32_t>& order) const;

 private:
  std::vector<Entry> entries_;
};

// Gather helper for Permute callbacks: v[i] = old v[order[i]].
template <class T>
void permute_vector(std::vector<T>& v, const std::vector<std::uint32_t>& order) {
  if (v.empty()) return;
  std::vector<T> out(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) out[i] = v[order[i]];
  v.swap(out);
}

}  // namespace lpbf::core
