#pragma once
// Arithmetic over dotted scene keys for design constraints, e.g.
// "laser.power_W / laser.speed_m_per_s" (linear energy density, J/m): numbers, keys,
// + - * /, unary minus, parentheses. Parsed once (errors name the design line), evaluated per point.
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace lpbf::campaign {

class Expr {
 public:
  // Throws lpbf::Error "<origin>: ..." for a syntax error or a key that is not a numeric scene key.
  static Expr parse(const std::string& text, const std::string& origin);
  // Value on a resolved scene; a key whose value is null (unset) makes the result NaN.
  double eval(const nlohmann::json& resolved_scene) const;
  const std::vector<std::string>& keys() const { return keys_; }

  struct Node;

 private:
  std::shared_ptr<const Node> root_;
  std::vector<std::string> keys_;
};

}  // namespace lpbf::campaign
