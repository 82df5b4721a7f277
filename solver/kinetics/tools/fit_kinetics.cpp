// fit_kinetics: the NLopt fit behind solver/kinetics/ti64_kinetics.toml (run it through
// scripts/fit-kinetics; physics.md 1.3).
//
// Data: the digitised 1 % and 50 % isothermal TTT curves of alpha_gb and alpha_wid
// (data/ti64_ttt_alpha_gb_alpha_wid_digitised.csv, Murgau et al. 2012 Fig. 11 as
// digitised in I-Form/XinyuYang_JMP_2021), trust B.
// Model, per curve (kinetics.hpp NoseCurve), 5 parameters each:
//   ln t_f(T) = ln_t0 + Q / T + B / (T dT^2) - p ln dT,   dT = T_top - T
// Objective per curve: sum of w_i r_i^2, r_i = (ln t_model(T_i) - ln t_i) / sigma_i with the
// effective variance sigma_i^2 = s_t^2 + (d ln t/dT)^2 s_T^2 (errors in both axes: the data
// README's +-0.05 decade in t and +-3 K in T), the slope taken from the digitised curve itself
// (two neighbours either side, |slope| <= 10 per K), so near-vertical branches are not forced
// through in t and the model cannot buy weight by steepening itself; w_i = 0.25 at the figure's
// axis edge (t >= 5e5 s) and within 50 K of the 1273 K end of the curves (data README).
// Algorithm, per curve: for fixed T_top the model is linear in (ln_t0, Q, B, p), so T_top is
// scanned (120 values from 0.05 K to 500 K above the curve's last point) with a weighted
// linear least-squares solve at each; the best five become starts of an NLopt LN_BOBYQA
// polish of all five parameters within bounds (B >= 100 K^3, Q >= 0, 0 <= p <= 8).
// Then per phase: the 50 % curve must lie at least exp(4.2336/5) right of the 1 % one in the
// kinetic window (Avrami n <= 5); if not, the phase's 10 parameters are refitted jointly with
// a penalty. Check: continuous cooling 1400 K -> 300 K with the murgau model (defaults) against
// the Ahmed & Rack 1998 regimes (ti64_microstructure_vs_cooling_rate.csv): below 20 K/s no
// alpha' and diffusional alpha >= 0.85 (an alpha + beta microstructure); from 410 K/s
// alpha' >= 0.85 (physics.md 1.11 item 7). If the TTT optimum violates a regime, all 20
// parameters are refitted jointly with a quadratic penalty on the violations.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <fmt/core.h>
#include <fmt/os.h>
#include <nlopt.hpp>

#include "solver/kinetics/history.hpp"
#include "solver/kinetics/jmak.hpp"
#include "solver/kinetics/kinetics.hpp"
#include "solver/kinetics/nose_file.hpp"

namespace {

using lpbf::kinetics::NoseCurve;

constexpr double kLn10 = 2.302585092994046;
constexpr double kSigmaLnT = 0.05 * kLn10;  // 0.05 decade
constexpr double kSigmaT_K = 3.0;
constexpr double kMaxSlopePerK = 10.0;
constexpr double kLowWeight = 0.25;
constexpr double kAxisEdge_s = 5e5;
constexpr double kCurveEnd_K = 1273.15;  // the curves end near 1000 C
constexpr double kMinGapLn = 4.2336363061949145 / lpbf::kinetics::kNoseMaxN;
constexpr double kTransus_K = 1268.0;    // model default: kinetics are clipped here
constexpr unsigned kDim = 5;             // per curve: T_top, ln_t0, Q, ln B, p

struct Point {
  double T_K, ln_t, weight, sigma2;
};

struct Curve {
  std::string name;  // e.g. agb_1pct
  std::vector<Point> pts;
  double T_min_K = 1e9, T_max_K = 0;
};

struct Phase {
  std::string name;
  Curve c1, c50;
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

std::map<std::string, Phase> read_ttt(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::string line;
  std::getline(in, line);
  const auto head = split(line);
  auto col = [&](const char* name) {
    const auto it = std::find(head.begin(), head.end(), name);
    if (it == head.end()) throw std::runtime_error(fmt::format("{}: no column {}", path, name));
    return static_cast<std::size_t>(it - head.begin());
  };
  const auto c_curve = col("curve"), c_phase = col("phase"), c_frac = col("fraction"), c_T = col("T_K"),
             c_t = col("t_s");
  std::map<std::string, Phase> out;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const auto c = split(line);
    auto& ph = out[c[c_phase]];
    ph.name = c[c_phase];
    Curve& cv = std::stod(c[c_frac]) > 0.25 ? ph.c50 : ph.c1;
    cv.name = c[c_curve];
    const double T = std::stod(c[c_T]), t = std::stod(c[c_t]);
    const double w = (t >= kAxisEdge_s || T > kCurveEnd_K - 50.0) ? kLowWeight : 1.0;
    cv.pts.push_back({T, std::log(t), w, 0.0});
    cv.T_min_K = std::min(cv.T_min_K, T);
    cv.T_max_K = std::max(cv.T_max_K, T);
  }
  // Rows follow each curve in order: the local slope from the neighbours on the same curve.
  for (auto& [name, ph] : out)
    for (Curve* cv : {&ph.c1, &ph.c50}) {
      auto& v = cv->pts;
      for (std::size_t i = 0; i < v.size(); ++i) {
        const std::size_t a = i >= 2 ? i - 2 : 0, b = std::min(i + 2, v.size() - 1);
        const double dT = v[b].T_K - v[a].T_K;
        const double slope =
            std::abs(dT) > 1e-9 ? std::min(std::abs((v[b].ln_t - v[a].ln_t) / dT), kMaxSlopePerK) : kMaxSlopePerK;
        v[i].sigma2 = kSigmaLnT * kSigmaLnT + slope * slope * kSigmaT_K * kSigmaT_K;
      }
    }
  return out;
}

// x = [T_top, ln_t0, Q, ln B, p]
double ln_t(const double* x, double T) {
  return lpbf::kinetics::nose_ln_time(T, x[0], x[1], x[2], std::exp(x[3]), x[4]);
}

double chi2(const Curve& c, const double* x) {
  double s = 0;
  for (const auto& p : c.pts) {
    if (!(p.T_K < x[0])) return 1e12;
    const double r = ln_t(x, p.T_K) - p.ln_t;
    s += p.weight * r * r / p.sigma2;
  }
  return s;
}

struct Stats {
  double rms_all = 0, rms_core = 0;  // plain RMS of log10 t residuals: all points, weight-1 points
  std::size_t n = 0, n_core = 0;
};

Stats stats(const Curve& c, const double* x) {
  Stats st;
  double s = 0, sc = 0;
  for (const auto& p : c.pts) {
    const double r = (ln_t(x, p.T_K) - p.ln_t) / kLn10;
    s += r * r;
    ++st.n;
    if (p.weight == 1.0) {
      sc += r * r;
      ++st.n_core;
    }
  }
  st.rms_all = std::sqrt(s / std::max<std::size_t>(st.n, 1));
  st.rms_core = std::sqrt(sc / std::max<std::size_t>(st.n_core, 1));
  return st;
}

// Penalty keeping t50 / t1 >= exp(kMinGapLn) over the phase's kinetic window.
double order_penalty(const double* x1, const double* x50, double T_min_K) {
  double pen = 0;
  for (double T = T_min_K; T < std::min({x1[0], x50[0], kTransus_K}); T += 2.0) {
    const double gap = ln_t(x50, T) - ln_t(x1, T);
    if (gap < kMinGapLn) pen += 1e3 * (kMinGapLn - gap) * (kMinGapLn - gap);
  }
  return pen;
}

void bounds(const Curve& c, std::vector<double>& lo, std::vector<double>& hi) {
  const std::vector<double> l = {c.T_max_K + 0.05, -100, 0, std::log(1e2), 0};
  const std::vector<double> h = {c.T_max_K + 500, 60, 1.2e5, std::log(1e10), 8};
  lo.insert(lo.end(), l.begin(), l.end());
  hi.insert(hi.end(), h.begin(), h.end());
}

template <class F>
void minimise(nlopt::algorithm alg, std::vector<double>& x, const std::vector<double>& lo, const std::vector<double>& hi,
              F& f, int maxeval) {
  nlopt::opt o(alg, static_cast<unsigned>(x.size()));
  o.set_lower_bounds(lo);
  o.set_upper_bounds(hi);
  o.set_min_objective(
      [](unsigned, const double* v, double*, void* data) { return (*static_cast<F*>(data))(v); }, &f);
  o.set_maxeval(maxeval);
  o.set_xtol_rel(1e-12);
  double best = 0;
  try {
    o.optimize(x, best);
  } catch (const nlopt::roundoff_limited&) {
  }
}

// Weighted linear least squares for (ln_t0, Q, ln B, p) at a fixed T_top, clipped into the
// bounds: a start point for the polish.
std::vector<double> linear_start(const Curve& c, double T_top, const std::vector<double>& lo,
                                 const std::vector<double>& hi) {
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  Eigen::Vector4d b = Eigen::Vector4d::Zero();
  for (const auto& p : c.pts) {
    const double dT = T_top - p.T_K;
    const Eigen::Vector4d row(1.0, 1.0 / p.T_K, 1.0 / (p.T_K * dT * dT), -std::log(dT));
    const double w = p.weight / p.sigma2;
    A += w * row * row.transpose();
    b += w * p.ln_t * row;
  }
  const Eigen::Vector4d v = A.ldlt().solve(b);
  std::vector<double> x = {T_top, v[0], v[1], std::log(std::max(v[2], 1e2)), v[3]};
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::clamp(x[i], lo[i], hi[i]);
  return x;
}

std::vector<double> fit_curve(const Curve& c) {
  std::vector<double> lo, hi;
  bounds(c, lo, hi);
  auto f = [&](const double* v) { return chi2(c, v); };
  std::vector<std::pair<double, std::vector<double>>> starts;
  for (int i = 0; i < 120; ++i) {
    const double offset = 0.05 * std::pow(1e4, i / 119.0);  // 0.05 K .. 500 K
    auto x = linear_start(c, c.T_max_K + offset, lo, hi);
    starts.emplace_back(f(x.data()), x);
  }
  std::sort(starts.begin(), starts.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<double> best;
  double best_f = 1e300;
  for (std::size_t k = 0; k < 5; ++k) {
    auto x = starts[k].second;
    minimise(nlopt::LN_BOBYQA, x, lo, hi, f, 20000);
    minimise(nlopt::LN_BOBYQA, x, lo, hi, f, 20000);  // restart: BOBYQA's trust region shrinks early
    if (const double v = f(x.data()); v < best_f) {
      best_f = v;
      best = x;
    }
  }
  return best;
}

NoseCurve to_nose(const std::vector<double>& x, double T_min_K) {  // x = [curve 1 %, curve 50 %]
  NoseCurve n;
  n.T_min_K = T_min_K;
  n.T_top_1pct_K = x[0];
  n.ln_t0_1pct = x[1];
  n.Q_1pct_K = x[2];
  n.B_1pct_K3 = std::exp(x[3]);
  n.p_1pct = x[4];
  n.T_top_50pct_K = x[5];
  n.ln_t0_50pct = x[6];
  n.Q_50pct_K = x[7];
  n.B_50pct_K3 = std::exp(x[8]);
  n.p_50pct = x[9];
  return n;
}

struct RegimeRow {
  double rate, alpha_ms, diffusional, beta;
};

const std::vector<double> kRates = {1, 10, 20, 100, 410, 1e3, 1e4, 1e5};

std::vector<RegimeRow> cooling_sweep(const lpbf::kinetics::Params& p) {
  const auto model = lpbf::kinetics::make_phase_model("murgau", p);
  std::vector<RegimeRow> rows;
  for (double rate : kRates) {
    const auto h = lpbf::kinetics::constant_rate_history(1400.0, rate, 300.0, 1.0);
    const auto r = lpbf::kinetics::run_history(*model, h.t_s, h.T_K, lpbf::kinetics::Initial::beta);
    rows.push_back({rate, r.final.alpha_ms, r.final.alpha_gb + r.final.alpha_wid, r.final.beta});
  }
  return rows;
}

// Quadratic violation of the Ahmed & Rack regimes (0 when all hold).
double regime_violation(const std::vector<RegimeRow>& rows) {
  double v = 0;
  for (const auto& r : rows) {
    if (r.rate < 20) {
      v += r.alpha_ms * r.alpha_ms;
      if (r.diffusional < 0.85) v += (0.85 - r.diffusional) * (0.85 - r.diffusional);
    }
    if (r.rate >= 410 && r.alpha_ms < 0.85) v += (0.85 - r.alpha_ms) * (0.85 - r.alpha_ms);
  }
  return v;
}

struct PhaseFit {
  const Phase* data;
  std::vector<double> x;  // 10 parameters
  double T_min_K() const { return data->c50.T_min_K; }
  double objective() const {
    return chi2(data->c1, x.data()) + chi2(data->c50, x.data() + kDim) +
           order_penalty(x.data(), x.data() + kDim, T_min_K());
  }
};

PhaseFit fit_phase(const Phase& ph) {
  PhaseFit f{&ph, fit_curve(ph.c1)};
  const auto x50 = fit_curve(ph.c50);
  f.x.insert(f.x.end(), x50.begin(), x50.end());
  if (order_penalty(f.x.data(), f.x.data() + kDim, f.T_min_K()) > 0) {
    std::vector<double> lo, hi;
    bounds(ph.c1, lo, hi);
    bounds(ph.c50, lo, hi);
    auto obj = [&](const double* v) {
      return chi2(ph.c1, v) + chi2(ph.c50, v + kDim) + order_penalty(v, v + kDim, f.T_min_K());
    };
    minimise(nlopt::LN_BOBYQA, f.x, lo, hi, obj, 20000);
  }
  return f;
}

void write_toml(const std::string& path, const std::vector<PhaseFit>& fits, const std::string& stage,
                const std::vector<RegimeRow>& rows) {
  auto out = fmt::output_file(path);
  out.print(
      "# Ti-6Al-4V TTT nose curves of the murgau model's alpha_gb and alpha_wid JMAK kinetics.\n"
      "# WRITTEN BY scripts/fit-kinetics (solver/kinetics/tools/fit_kinetics.cpp): do not hand-edit.\n"
      "#\n"
      "# Form (physics.md 1.3 (iii)), per curve f in {{1 %, 50 %}}, t in s, T in K, dT = T_top_f - T:\n"
      "#   ln t_f(T) = ln_t0_f + Q_f / T + B_f / (T dT^2) - p_f ln dT\n"
      "# (Q: diffusion activation temperature; B: nucleation barrier ~ 1/dT^2; p: growth driving force ~ dT^p).\n"
      "# n(T) = ln(0.0145) / ln(t_1%/t_50%) clamped to [0.3, 5], k(T) = -ln(0.99) / t_1%^n;\n"
      "# active for T_min_K <= T < min(T_top_1pct_K, T_top_50pct_K, kinetics.beta_transus_K).\n"
      "# Data: data/ti64_ttt_alpha_gb_alpha_wid_digitised.csv (Murgau et al. 2012 Fig. 11 as digitised\n"
      "# in I-Form/XinyuYang_JMP_2021 @cee67f2, TTT value.xls; trust B). The curves end near 1273 K; the model\n"
      "# clips the kinetics at kinetics.beta_transus_K (1268 K) rather than rescaling them.\n"
      "# Objective: effective-variance chi2 in ln t (0.05 decade, 3 K, slope from the data), axis edge\n"
      "# (t >= 5e5 s) and the last 50 K below 1273 K weighted 0.25. Per curve: T_top scan with linear least squares,\n"
      "# then NLopt LN_BOBYQA from the five best starts.\n"
      "# Cooling-rate check (1400 K -> 300 K, murgau defaults) vs Ahmed & Rack 1998: {}.\n"
      "#   rate K/s: alpha_ms / alpha_gb+alpha_wid / beta\n",
      stage);
  for (const auto& r : rows)
    out.print("#   {:>8g}: {:.4f} / {:.4f} / {:.4f}\n", r.rate, r.alpha_ms, r.diffusional, r.beta);
  for (const auto& f : fits) {
    const auto n = to_nose(f.x, f.T_min_K());
    const auto s1 = stats(f.data->c1, f.x.data()), s50 = stats(f.data->c50, f.x.data() + kDim);
    out.print("\n[{}]\n", f.data->name);
    out.print("T_min_K = {:.10g}  # K: lowest point of the digitised 50 % curve (axis edge 1e6 s)\n", n.T_min_K);
    const char* tags[2] = {"1pct", "50pct"};
    const Stats* st[2] = {&s1, &s50};
    const Curve* cv[2] = {&f.data->c1, &f.data->c50};
    for (int k = 0; k < 2; ++k) {
      const double* x = f.x.data() + k * kDim;
      out.print("# {} curve {}: {} points, chi2 {:.5g}, RMS log10(t) residual {:.4f} (all) {:.4f} (weight-1 points)\n",
                tags[k], cv[k]->name, st[k]->n, chi2(*cv[k], x), st[k]->rms_all, st[k]->rms_core);
      out.print("T_top_{}_K = {:.10g}  # K\n", tags[k], x[0]);
      out.print("ln_t0_{} = {:.10g}  # ln(s)\n", tags[k], x[1]);
      out.print("Q_{}_K = {:.10g}  # K\n", tags[k], x[2]);
      out.print("B_{}_K3 = {:.10g}  # K^3\n", tags[k], std::exp(x[3]));
      out.print("p_{} = {:.10g}  # -\n", tags[k], x[4]);
    }
  }
  out.close();
}

}  // namespace

int main(int argc, char** argv) {
  std::string data_dir, out_path, residuals_path;
  bool check_only = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--data" && i + 1 < argc) data_dir = argv[++i];
    else if (a == "--out" && i + 1 < argc) out_path = argv[++i];
    else if (a == "--residuals" && i + 1 < argc) residuals_path = argv[++i];
    else if (a == "--check") check_only = true;
    else {
      std::fprintf(stderr,
                   "usage: fit_kinetics --data DATA_DIR [--out FILE.toml] [--residuals FILE.csv] | --check\n"
                   "  --check: only run the cooling-rate check with the compiled-in nose curves\n");
      return 2;
    }
  }
  try {
    auto params = lpbf::kinetics::default_params();
    auto print_rows = [](const std::vector<RegimeRow>& rows) {
      for (const auto& r : rows)
        fmt::print("  {:>8g} K/s  alpha_ms {:.4f}  alpha_gb+alpha_wid {:.4f}  beta {:.4f}\n", r.rate, r.alpha_ms,
                   r.diffusional, r.beta);
    };
    if (check_only) {
      fmt::print("cooling 1400 K -> 300 K, murgau, compiled-in nose curves:\n");
      print_rows(cooling_sweep(params));
      return 0;
    }
    if (data_dir.empty()) throw std::runtime_error("--data is required");
    const auto phases = read_ttt(data_dir + "/ti64_ttt_alpha_gb_alpha_wid_digitised.csv");
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<PhaseFit> fits = {fit_phase(phases.at("alpha_gb")), fit_phase(phases.at("alpha_wid"))};
    auto apply = [&] {
      params.nose_gb = to_nose(fits[0].x, fits[0].T_min_K());
      params.nose_wid = to_nose(fits[1].x, fits[1].T_min_K());
      params.nz_gb_above_K = lpbf::kinetics::gb_wid_crossing_K(params);
    };
    apply();
    auto rows = cooling_sweep(params);
    std::string stage = "TTT fit alone satisfies the regimes (penalty inactive)";
    if (regime_violation(rows) > 0) {
      std::vector<double> x(fits[0].x), lo, hi;
      x.insert(x.end(), fits[1].x.begin(), fits[1].x.end());
      for (const auto& f : fits) {
        bounds(f.data->c1, lo, hi);
        bounds(f.data->c50, lo, hi);
      }
      auto obj = [&](const double* v) {
        fits[0].x.assign(v, v + 2 * kDim);
        fits[1].x.assign(v + 2 * kDim, v + 4 * kDim);
        apply();
        return fits[0].objective() + fits[1].objective() + 1e4 * regime_violation(cooling_sweep(params));
      };
      minimise(nlopt::LN_BOBYQA, x, lo, hi, obj, 3000);
      obj(x.data());
      rows = cooling_sweep(params);
      stage = fmt::format("joint refit with regime penalty; remaining violation {:.3g}", regime_violation(rows));
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    for (const auto& f : fits) {
      const auto s1 = stats(f.data->c1, f.x.data()), s50 = stats(f.data->c50, f.x.data() + kDim);
      fmt::print("{:<9}: chi2 {:.5g} (1 %: {:.5g}, 50 %: {:.5g}); RMS log10 t residual 1 %: {:.3f} all / {:.3f} core, "
                 "50 %: {:.3f} / {:.3f}; T_top {:.1f} / {:.1f} K\n",
                 f.data->name, f.objective(), chi2(f.data->c1, f.x.data()), chi2(f.data->c50, f.x.data() + kDim),
                 s1.rms_all, s1.rms_core, s50.rms_all, s50.rms_core, f.x[0], f.x[kDim]);
    }
    fmt::print("alpha_gb / alpha_wid 1 % curves cross at {:.1f} K (nitzler split)\n", params.nz_gb_above_K);
    fmt::print("regimes: {} (fit {:.1f} s)\n", stage, secs);
    print_rows(rows);

    if (!residuals_path.empty()) {
      auto out = fmt::output_file(residuals_path);
      out.print("curve,T_K,log10_t_data,log10_t_model,weight,sigma_log10\n");
      for (const auto& f : fits)
        for (int k = 0; k < 2; ++k) {
          const Curve& cv = k ? f.data->c50 : f.data->c1;
          for (const auto& p : cv.pts)
            out.print("{},{:.4f},{:.5f},{:.5f},{},{:.5f}\n", cv.name, p.T_K, p.ln_t / kLn10,
                      ln_t(f.x.data() + k * kDim, p.T_K) / kLn10, p.weight, std::sqrt(p.sigma2) / kLn10);
        }
      out.close();
      fmt::print("wrote {}\n", residuals_path);
    }
    if (!out_path.empty()) {
      write_toml(out_path, fits, stage, rows);
      fmt::print("wrote {}\n", out_path);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fit_kinetics: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
