// `lpbf kinetics` on hostile histories: a CSV saved with a UTF-8 byte-order mark, times and
// temperatures the integrator cannot handle, ramps with absurd rates, and a phase model whose
// fractions stop being finite. Every refusal is exit 2 naming the row or option; nothing that
// reaches the JSON is non-finite.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "solver/base/error.hpp"
#include "solver/io/temperature_history.hpp"
#include "solver/kinetics/history.hpp"
#include "solver/kinetics/kinetics.hpp"
#include "tests/campaign/helpers.hpp"

namespace {

using namespace lpbf::campaign::test;

// `lpbf kinetics ARGS` in `dir`, with the history text (if any) written to dir/h.csv.
RunResult kinetics(const fs::path& dir, const std::vector<std::string>& args, const std::string& history = "") {
  if (!history.empty()) write(dir / "h.csv", history);
  std::vector<std::string> argv = {"kinetics"};
  argv.insert(argv.end(), args.begin(), args.end());
  return run_lpbf(argv, dir);
}

// Exit 2, the message names `needle`, and no JSON with non-finite values was printed.
void expect_refused(const RunResult& r, const std::string& needle, const std::string& what) {
  EXPECT_EQ(r.code, 2) << what << "\n" << r.out << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << what << ": expected '" << needle << "' in\n" << r.err;
  EXPECT_EQ(r.out.find("null"), std::string::npos) << what << "\n" << r.out;
}

// Every fraction in the printed JSON is a finite number in [0, 1].
void expect_finite_fractions(const RunResult& r, const std::string& what) {
  ASSERT_EQ(r.code, 0) << what << "\n" << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* k : {"beta", "alpha_gb", "alpha_wid", "alpha_ms"}) {
    ASSERT_TRUE(j.at(k).is_number()) << what << " " << k << "\n" << r.out;
    EXPECT_GE(j.at(k).get<double>(), 0.0) << what << " " << k;
    EXPECT_LE(j.at(k).get<double>(), 1.0) << what << " " << k;
  }
}

// A model that works until it is handed temperature `poison_K`, then returns NaN fractions.
class PoisonedModel : public lpbf::kinetics::PhaseModel {
 public:
  explicit PoisonedModel(double poison_K) : poison_K_(poison_K), params_(lpbf::kinetics::default_params()) {}
  void update(lpbf::kinetics::PhaseState& s, const double*, const double* T_new_K, double, const std::uint32_t*,
              std::size_t) const override {
    if (T_new_K[0] == poison_K_) s.beta[0] = std::numeric_limits<double>::quiet_NaN();
  }
  std::string_view name() const override { return "poisoned"; }
  const lpbf::kinetics::Params& params() const override { return params_; }

 private:
  double poison_K_;
  lpbf::kinetics::Params params_;
};

}  // namespace

TEST(Probe19, Item21_HistoryCsvWithAUtf8ByteOrderMarkIsAccepted) {
  const auto dir = scratch("probe19-21-history-bom");
  const auto r = kinetics(dir, {"--history", "h.csv"}, "\xEF\xBB\xBFt_s,T_K\n0,1400\n1e-3,300\n");
  expect_finite_fractions(r, "BOM history");
  const auto h = lpbf::io::parse_temperature_history("\xEF\xBB\xBFt_s,T_K\r\n0,1400\r\n1e-3,300\r\n", "bom.csv");
  EXPECT_EQ(h.t_s.size(), 2u);
}

TEST(Probe19, Item22_AHistoryTimeOf1e300IsRefusedNamingItsRow) {
  const auto dir = scratch("probe19-22-history-1e300");
  expect_refused(kinetics(dir, {"--history", "h.csv"}, "t_s,T_K\n0,1400\n1e300,300\n"), "h.csv:3", "t = 1e300");
  // The same row after a blank line and a comment-free CRLF file: the row number is the file's line.
  expect_refused(kinetics(dir, {"--history", "h.csv"}, "t_s,T_K\r\n0,1400\r\n\r\n1e-3,1000\r\n1e300,300\r\n"), "h.csv:5",
                 "t = 1e300 on line 5");
}

TEST(Probe19, Item22_HistoryStepsAndTemperaturesTheIntegratorCannotHandleAreRefusedNamingTheRow) {
  const auto dir = scratch("probe19-22-history-steps");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"t_s,T_K\n0,1400\n1e-300,300\n", "h.csv:3"},             // a step far below any physical one
      {"t_s,T_K\n0,1400\n1e-3,1e300\n", "h.csv:3"},             // a temperature no solid has
      {"t_s,T_K\n-1e308,1400\n1e308,300\n", "h.csv:3"},         // finite times whose step is not
      {"t_s,T_K\n0,1400\n1e-3,300\n1e-3,310\n", "h.csv:4"},     // time not increasing
      {"t_s,T_K\n0,1400\n1e-3,-5\n", "h.csv:3"},                // negative kelvin
      {"t_s,T_K\n0,1400\n1e-3,nan\n", "h.csv:3"},               // not finite
  };
  for (const auto& [text, row] : cases) expect_refused(kinetics(dir, {"--history", "h.csv"}, text), row, text);
  // Long holds and short steps of physical size still run.
  expect_finite_fractions(kinetics(dir, {"--history", "h.csv"}, "t_s,T_K\n0,1400\n1e-9,1390\n3.6e4,900\n"), "1 ns step, 10 h hold");
}

TEST(Probe19, Item22_RampRatesThatAreZeroNegativeOrAbsurdAreRefusedWithAClearMessage) {
  const auto dir = scratch("probe19-22-ramp");
  for (const std::string rate : {"0", "-5", "1e-300", "1e300", "inf", "nan"})
    expect_refused(kinetics(dir, {"--from", "1400", "--rate", rate, "--to", "300"}), "--rate", "rate " + rate);
  // Temperatures the ramp would need ~1e300 points for.
  expect_refused(kinetics(dir, {"--from", "1e300", "--rate", "1000", "--to", "300"}), "--from", "from 1e300");
  // The slowest and fastest physical rates still run.
  for (const std::string rate : {"1e-3", "1e9"})
    expect_finite_fractions(kinetics(dir, {"--from", "1400", "--rate", rate, "--to", "300"}), "rate " + rate);
}

TEST(Probe19, Item22_ANonFiniteFractionAfterAStepIsAnErrorNamingThatPoint) {
  const PoisonedModel model(777.0);
  const std::vector<double> t = {0, 1e-3, 2e-3, 3e-3}, T = {1400, 1000, 777, 300};
  try {
    (void)lpbf::kinetics::run_history(model, t, T, lpbf::kinetics::Initial::beta);
    FAIL() << "a NaN fraction was returned";
  } catch (const lpbf::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("point 3"), std::string::npos) << m;
    EXPECT_NE(m.find("not finite"), std::string::npos) << m;
  }
}
