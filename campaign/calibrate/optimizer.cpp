#include "campaign/calibrate/optimizer.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>

#include <fmt/core.h>
#include <nlopt.hpp>

namespace lpbf::calibrate {

namespace {

struct Tracker {
  const UnitObjective* f;
  int evaluations = 0;
  double best = std::numeric_limits<double>::infinity();
  Eigen::VectorXd best_u;
  std::exception_ptr error;
};

double trampoline(const std::vector<double>& x, std::vector<double>&, void* data) {
  auto* t = static_cast<Tracker*>(data);
  Eigen::VectorXd u(static_cast<Eigen::Index>(x.size()));
  for (std::size_t i = 0; i < x.size(); ++i) u[static_cast<Eigen::Index>(i)] = std::clamp(x[i], 0.0, 1.0);
  double v = 0;
  try {
    v = (*t->f)(u);
  } catch (...) {
    t->error = std::current_exception();
    throw nlopt::forced_stop();
  }
  ++t->evaluations;
  if (!std::isfinite(v)) v = std::numeric_limits<double>::max() / 4;  // keep NLopt's arithmetic finite
  if (v < t->best) {
    t->best = v;
    t->best_u = u;
  }
  return v;
}

std::string result_text(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "success";
    case nlopt::STOPVAL_REACHED: return "objective reached the stop value";
    case nlopt::FTOL_REACHED: return "objective change below ftol";
    case nlopt::XTOL_REACHED: return "parameter change below xtol";
    case nlopt::MAXEVAL_REACHED: return "evaluation budget spent";
    case nlopt::MAXTIME_REACHED: return "time budget spent";
    default: return fmt::format("nlopt result {}", static_cast<int>(r));
  }
}

nlopt::algorithm nlopt_algorithm(Algorithm a) {
  switch (a) {
    case Algorithm::Bobyqa: return nlopt::LN_BOBYQA;
    case Algorithm::Cobyla: return nlopt::LN_COBYLA;
    case Algorithm::Sbplx: return nlopt::LN_SBPLX;
    case Algorithm::Direct: return nlopt::GN_DIRECT_L;
    case Algorithm::Crs2: return nlopt::GN_CRS2_LM;
  }
  return nlopt::LN_BOBYQA;
}

// One NLopt run from u (updated in place to NLopt's answer); returns the stop reason.
std::string run(Tracker& t, nlopt::algorithm alg, Eigen::VectorXd& u, int budget, const OptimiserOptions& o,
                double step) {
  const auto n = static_cast<unsigned>(u.size());
  nlopt::opt opt(alg, n);
  opt.set_lower_bounds(0.0);
  opt.set_upper_bounds(1.0);
  opt.set_min_objective(trampoline, &t);
  opt.set_maxeval(std::max(1, budget));
  opt.set_xtol_abs(o.xtol);
  if (o.ftol_abs > 0) opt.set_ftol_abs(o.ftol_abs);
  if (alg != nlopt::GN_DIRECT_L && alg != nlopt::GN_CRS2_LM) {
    // Keep the first step inside the box, else BOBYQA shrinks it silently.
    std::vector<double> dx(n);
    for (unsigned i = 0; i < n; ++i) dx[i] = std::min(step, std::max(u[i], 1.0 - u[i]));
    opt.set_initial_step(dx);
  }
  std::vector<double> x(u.data(), u.data() + n);
  double f = 0;
  std::string why;
  try {
    why = result_text(opt.optimize(x, f));
  } catch (const nlopt::forced_stop&) {
    why = "stopped by the objective";
  } catch (const nlopt::roundoff_limited&) {
    why = "limited by rounding (usually converged)";
  } catch (const std::exception& e) {
    why = fmt::format("nlopt failure: {}", e.what());
  }
  for (unsigned i = 0; i < n; ++i) u[i] = std::clamp(x[i], 0.0, 1.0);
  return why;
}

}  // namespace

std::string algorithm_name(Algorithm a) {
  switch (a) {
    case Algorithm::Bobyqa: return "bobyqa";
    case Algorithm::Cobyla: return "cobyla";
    case Algorithm::Sbplx: return "sbplx";
    case Algorithm::Direct: return "direct";
    case Algorithm::Crs2: return "crs2";
  }
  return "?";
}

bool is_global(Algorithm a) { return a == Algorithm::Direct || a == Algorithm::Crs2; }

OptimiserResult minimise_in_unit_box(const UnitObjective& f, const Eigen::VectorXd& u0, const OptimiserOptions& o) {
  Tracker t;
  t.f = &f;
  Eigen::VectorXd u = u0.cwiseMax(0.0).cwiseMin(1.0);
  OptimiserResult r;
  if (is_global(o.algorithm)) {
    nlopt::srand(o.seed);
    const int global_budget = std::max(1, 2 * o.max_evaluations / 3);
    const std::string g = run(t, nlopt_algorithm(o.algorithm), u, global_budget, o, o.initial_step);
    if (t.error) std::rethrow_exception(t.error);
    u = t.best_u;
    const int left = o.max_evaluations - t.evaluations;
    if (left > 0) {
      const std::string p = run(t, nlopt::LN_BOBYQA, u, left, o, std::min(o.initial_step, 0.05));
      r.stop = fmt::format("{} ({}), then bobyqa polish: {}", algorithm_name(o.algorithm), g, p);
    } else {
      r.stop = fmt::format("{}: {}; no budget left for the polish", algorithm_name(o.algorithm), g);
    }
  } else {
    r.stop = run(t, nlopt_algorithm(o.algorithm), u, o.max_evaluations, o, o.initial_step);
  }
  if (t.error) std::rethrow_exception(t.error);
  r.u = t.best_u;
  r.value = t.best;
  r.evaluations = t.evaluations;
  return r;
}

}  // namespace lpbf::calibrate
