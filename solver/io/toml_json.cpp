#include "solver/io/toml_json.hpp"

namespace lpbf::io {

nlohmann::json toml_to_json(const toml::node& n) {
  using nlohmann::json;
  if (auto v = n.as_integer()) return v->get();
  if (auto v = n.as_floating_point()) return v->get();
  if (auto v = n.as_boolean()) return v->get();
  if (auto v = n.as_string()) return v->get();
  if (auto a = n.as_array()) {
    json out = json::array();
    for (const auto& e : *a) out.push_back(toml_to_json(e));
    return out;
  }
  if (auto t = n.as_table()) {
    json out = json::object();
    for (const auto& [key, val] : *t) out[std::string(key.str())] = toml_to_json(val);
    return out;
  }
  return nullptr;
}

}  // namespace lpbf::io
