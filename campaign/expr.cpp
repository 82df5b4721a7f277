#include "campaign/expr.hpp"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <limits>

#include <fmt/core.h>

#include "solver/core/error.hpp"
#include "solver/io/scene.hpp"
#include "solver/io/scene_schema.hpp"

namespace lpbf::campaign {

struct Expr::Node {
  char op = 0;            // 'n' number, 'k' key, '~' negate, or + - * /
  double value = 0.0;
  std::string key;
  std::shared_ptr<const Node> a, b;
};

namespace {

using NodeP = std::shared_ptr<const Expr::Node>;

// Recursive descent: sum := term (('+'|'-') term)*, term := unary (('*'|'/') unary)*,
// unary := '-' unary | atom, atom := number | key | '(' sum ')'.
class Parser {
 public:
  Parser(const std::string& s, const std::string& origin, std::vector<std::string>& keys)
      : s_(s), origin_(origin), keys_(keys) {}

  NodeP parse() {
    auto n = sum();
    skip();
    if (i_ != s_.size()) fail(fmt::format("unexpected '{}'", s_.substr(i_, 1)));
    return n;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(fmt::format("{}: constraint expression \"{}\": {} at column {}", origin_, s_, what, i_ + 1));
  }
  void skip() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  bool eat(char c) {
    skip();
    if (i_ < s_.size() && s_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }
  static NodeP bin(char op, NodeP a, NodeP b) {
    auto n = std::make_shared<Expr::Node>();
    n->op = op;
    n->a = std::move(a);
    n->b = std::move(b);
    return n;
  }
  NodeP sum() {
    auto n = term();
    for (;;) {
      if (eat('+')) n = bin('+', n, term());
      else if (eat('-')) n = bin('-', n, term());
      else return n;
    }
  }
  NodeP term() {
    auto n = unary();
    for (;;) {
      if (eat('*')) n = bin('*', n, unary());
      else if (eat('/')) n = bin('/', n, unary());
      else return n;
    }
  }
  NodeP unary() {
    if (eat('-')) return bin('~', unary(), nullptr);
    return atom();
  }
  NodeP atom() {
    skip();
    if (eat('(')) {
      auto n = sum();
      if (!eat(')')) fail("expected ')'");
      return n;
    }
    if (i_ >= s_.size()) fail("expected a number or a scene key");
    auto n = std::make_shared<Expr::Node>();
    const char c = s_[i_];
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') {
      const char* begin = s_.c_str() + i_;
      char* end = nullptr;
      n->op = 'n';
      n->value = std::strtod(begin, &end);
      i_ += static_cast<std::size_t>(end - begin);
      return n;
    }
    if (std::isalpha(static_cast<unsigned char>(c))) {
      const std::size_t start = i_;
      while (i_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[i_])) || s_[i_] == '_' || s_[i_] == '.')) ++i_;
      n->op = 'k';
      n->key = s_.substr(start, i_ - start);
      const auto* k = io::find_scene_key(n->key);
      if (!k) {
        const auto hint = io::closest_scene_key(n->key);
        i_ = start;
        fail(fmt::format("'{}' is not a scene key{}", n->key, hint.empty() ? "" : fmt::format(" (did you mean '{}'?)", hint)));
      }
      if (k->type != io::KeyType::Number && k->type != io::KeyType::Integer) {
        i_ = start;
        fail(fmt::format("'{}' is not a numeric scene key", n->key));
      }
      keys_.push_back(n->key);
      return n;
    }
    fail(fmt::format("unexpected '{}'", std::string(1, c)));
  }

  const std::string& s_;
  const std::string& origin_;
  std::vector<std::string>& keys_;
  std::size_t i_ = 0;
};

double eval_node(const Expr::Node& n, const nlohmann::json& s) {
  switch (n.op) {
    case 'n': return n.value;
    case 'k': {
      if (!io::has_scene_value(s, n.key)) return std::numeric_limits<double>::quiet_NaN();
      const auto& v = io::scene_value(s, n.key);
      return v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN();
    }
    case '~': return -eval_node(*n.a, s);
    case '+': return eval_node(*n.a, s) + eval_node(*n.b, s);
    case '-': return eval_node(*n.a, s) - eval_node(*n.b, s);
    case '*': return eval_node(*n.a, s) * eval_node(*n.b, s);
    case '/': return eval_node(*n.a, s) / eval_node(*n.b, s);
  }
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

Expr Expr::parse(const std::string& text, const std::string& origin) {
  Expr e;
  e.root_ = Parser(text, origin, e.keys_).parse();
  return e;
}

double Expr::eval(const nlohmann::json& s) const { return eval_node(*root_, s); }

}  // namespace lpbf::campaign
