// `lpbf kinetics` end to end: JSON keys, trace file, and errors that name the row or option.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <unistd.h>
#include <sys/wait.h>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "solver/base/error.hpp"
#include "solver/io/temperature_history.hpp"

namespace {

struct Run {
  int code;
  std::string out, err;
};

std::filesystem::path tmp(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("lpbf_kinetics_cli_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir / name;
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Run run_kinetics(const std::string& args) {
  const auto out = tmp("stdout"), err = tmp("stderr");
  const std::string cmd = std::string(LPBF_BINARY) + " kinetics " + args + " >" + out.string() + " 2>" + err.string();
  const int status = std::system(cmd.c_str());
  return {WEXITSTATUS(status), slurp(out), slurp(err)};
}

std::string write(const std::string& name, const std::string& text) {
  const auto p = tmp(name);
  std::ofstream(p) << text;
  return p.string();
}

}  // namespace

TEST(KineticsCli, RampPrintsFractionsAsJson) {
  const auto r = run_kinetics("--model nitzler --from 1400 --rate 1000 --to 300 --initial beta");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* k : {"beta", "alpha_ms", "alpha_wid", "alpha_gb"}) ASSERT_TRUE(j.contains(k)) << k;
  EXPECT_NEAR(j["beta"].get<double>() + j["alpha_ms"].get<double>() + j["alpha_wid"].get<double>() +
                  j["alpha_gb"].get<double>(),
              1.0, 1e-12);
  EXPECT_EQ(j["model"], "nitzler");
  EXPECT_DOUBLE_EQ(j["peak_T_K"].get<double>(), 1400.0);
  EXPECT_NEAR(j["duration_s"].get<double>(), 1.1, 1e-12);
  EXPECT_GT(j["alpha_ms"].get<double>(), 0.85);
}

TEST(KineticsCli, HistoryAndTrace) {
  const auto csv = write("h.csv", "t_s,T_K\n0,300\n2e-4,2000\n1e-3,300\n");
  const auto trace = tmp("trace.csv").string();
  const auto r = run_kinetics("--history " + csv + " --initial alpha_ms --trace " + trace);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_DOUBLE_EQ(j["peak_T_K"].get<double>(), 2000.0);
  EXPECT_EQ(j["steps"], 2);
  const auto text = slurp(trace);
  EXPECT_EQ(text.rfind("t_s,T_K,beta,alpha_gb,alpha_wid,alpha_ms,cooling_rate_K_per_s\n", 0), 0u) << text;
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 4);
}

TEST(KineticsCli, MalformedHistoryNamesTheRow) {
  const auto bad_number = write("bad1.csv", "t_s,T_K\n0,300\n0.1,abc\n");
  auto r = run_kinetics("--history " + bad_number);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find(bad_number + ":3"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("T_K"), std::string::npos) << r.err;

  const auto backwards = write("bad2.csv", "t_s,T_K\n0,300\n0.2,400\n0.1,500\n");
  r = run_kinetics("--history " + backwards);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find(backwards + ":4"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("increasing"), std::string::npos) << r.err;

  const auto header = write("bad3.csv", "time,T\n0,300\n1,400\n");
  r = run_kinetics("--history " + header);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find(":1"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("t_s,T_K"), std::string::npos) << r.err;

  const auto columns = write("bad4.csv", "t_s,T_K\n0,300,7\n1,400\n");
  r = run_kinetics("--history " + columns);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find(columns + ":2"), std::string::npos) << r.err;
}

TEST(KineticsCli, BadOptionsExitNonZeroWithAMessage) {
  for (const std::string args : {"--from 1400 --rate -5 --to 300", "--from 1400 --rate 0 --to 300",
                                 "--from 1400 --rate abc --to 300", "--from 1400 --to 300",
                                 "--model jmak --from 1400 --rate 10 --to 300", "--from 1400 --rate 10 --to 300 --frobnicate",
                                 "--history x.csv --from 1400", "", "--from 300 --rate 10 --to 300",
                                 "--from 1400 --rate 10 --to 300 --set kinetics.Ms_K=2000"}) {
    const auto r = run_kinetics(args);
    EXPECT_NE(r.code, 0) << args;
    EXPECT_FALSE(r.err.empty()) << args;
  }
  EXPECT_NE(run_kinetics("--from 1400 --rate -5 --to 300").err.find("--rate"), std::string::npos);
  EXPECT_NE(run_kinetics("--from 1400 --rate 10 --to 300 --set kinetics.Ms_K=2000").err.find("Ms_K"), std::string::npos);
}

TEST(TemperatureHistory, ParserAcceptsCrlfAndBlankLines) {
  const auto h = lpbf::io::parse_temperature_history("t_s,T_K\r\n0, 300\r\n\r\n1e-3,+310.5\r\n", "x.csv");
  ASSERT_EQ(h.t_s.size(), 2u);
  EXPECT_DOUBLE_EQ(h.T_K[1], 310.5);
  EXPECT_THROW(lpbf::io::parse_temperature_history("t_s,T_K\n0,300\n", "x.csv"), lpbf::Error);
  EXPECT_THROW(lpbf::io::parse_temperature_history("t_s,T_K\n0,300\n1,-5\n", "x.csv"), lpbf::Error);
  EXPECT_THROW(lpbf::io::parse_temperature_history("t_s,T_K\n0,300\n1,inf\n", "x.csv"), lpbf::Error);
}
