#include "campaign/expr.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <limits>

#include <fmt/core.h>

#include "solver/base/error.hpp"
#include "solver/base/spelling.hpp"
#include "solver/io/scene.hpp"
#include "solver/io/scene_schema.hpp"

namespace lpbf::campaign {

struct Expr::Node {
  char op = 0;            // 'n' number, 'k' key, '~' negate, or + - * /
  int height = 1;         // levels below and including this node (bounds eval's recursion)
  double value = 0.0;
  std::string key;
  std::shared_ptr<const Node> a, b;
};

namespace {

using NodeP = std::shared_ptr<const Expr::Node>;

// Parsing, evaluating and freeing all recurse once per level: a bound keeps hostile input
// (30 000 parentheses, a 100 000-term sum) from overflowing the stack.
constexpr int kMaxDepth = 256;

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
    const auto shown = s_.size() > 80 ? s_.substr(0, 77) + "..." : s_;
    throw Error(fmt::format("{}: constraint expression \"{}\": {} at column {}", origin_, shown, what, i_ + 1));
  }
  [[noreturn]] void too_deep() const {
    fail(fmt::format("nested more than {} levels deep (parentheses, signs and operators in a row count)", kMaxDepth));
  }
  // One level of parser recursion for as long as it lives.
  struct Level {
    explicit Level(Parser& p) : p_(p) {
      if (++p_.depth_ > kMaxDepth) p_.too_deep();
    }
    ~Level() { --p_.depth_; }
    Level(const Level&) = delete;
    Level& operator=(const Level&) = delete;
    Parser& p_;
  };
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
  NodeP bin(char op, NodeP a, NodeP b) const {
    auto n = std::make_shared<Expr::Node>();
    n->op = op;
    n->height = 1 + std::max(a->height, b ? b->height : 0);
    if (n->height > kMaxDepth) too_deep();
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
    if (eat('-')) {
      const Level level(*this);
      return bin('~', unary(), nullptr);
    }
    return atom();
  }
  NodeP atom() {
    skip();
    if (eat('(')) {
      const Level level(*this);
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
        fail(fmt::format("'{}' is not a scene key{}", n->key, did_you_mean(hint)));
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
  int depth_ = 0;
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
