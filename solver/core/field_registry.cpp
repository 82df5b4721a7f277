#include "solver/core/field_registry.hpp"

#include <algorithm>

namespace lpbf::core {

void FieldRegistry::record(std::string_view name, std::string_view owner, std::size_t bytes, Permute permute) {
  for (auto& e : entries_) {
    if (e.name != name) continue;
    e.bytes = bytes;
    if (e.owner.find(owner) == std::string::npos) {
      e.owner.push_back(',');
      e.owner.append(owner);
    }
    if (permute) e.permute = std::move(permute);
    return;
  }
  entries_.push_back({std::string(name), std::string(owner), bytes, std::move(permute)});
}

void FieldRegistry::forget(std::string_view name) {
  std::erase_if(entries_, [&](const Entry& e) { return e.name == name; });
}

const FieldRegistry::Entry* FieldRegistry::find(std::string_view name) const {
  for (const auto& e : entries_)
    if (e.name == name) return &e;
  return nullptr;
}

bool FieldRegistry::owns_any(std::string_view owner) const {
  for (const auto& e : entries_) {
    std::string_view list = e.owner;
    while (!list.empty()) {
      const auto comma = list.find(',');
      if (list.substr(0, comma) == owner) return true;
      if (comma == std::string_view::npos) break;
      list.remove_prefix(comma + 1);
    }
  }
  return false;
}

std::size_t FieldRegistry::total_bytes() const {
  std::size_t sum = 0;
  for (const auto& e : entries_) sum += e.bytes;
  return sum;
}

void FieldRegistry::permute(const std::vector<std::uint32_t>& order) const {
  for (const auto& e : entries_)
    if (e.permute) e.permute(order);
}

}  // namespace lpbf::core
