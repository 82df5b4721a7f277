// The environment of child solvers: OMP_WAIT_POLICY=passive unless the user set it (spinning
// OpenMP threads of one solver would take the cores of the solvers beside it).
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "campaign/process.hpp"

using lpbf::campaign::child_environment;

namespace {

// Every OMP_WAIT_POLICY entry of an environment, in order.
std::vector<std::string> wait_policies(const std::vector<std::string>& env) {
  std::vector<std::string> out;
  for (const auto& e : env)
    if (e.starts_with("OMP_WAIT_POLICY=")) out.push_back(e);
  return out;
}

// Sets or clears a variable for one test and restores it afterwards.
struct ScopedEnv {
  std::string name;
  const char* saved;
  std::string saved_value;
  ScopedEnv(std::string n, const char* value) : name(std::move(n)), saved(std::getenv(name.c_str())) {
    if (saved) saved_value = saved;
    if (value) setenv(name.c_str(), value, 1);
    else unsetenv(name.c_str());
  }
  ~ScopedEnv() {
    if (saved) setenv(name.c_str(), saved_value.c_str(), 1);
    else unsetenv(name.c_str());
  }
};

}  // namespace

TEST(ChildEnvironment, SolversWaitPassivelyByDefault) {
  ScopedEnv unset("OMP_WAIT_POLICY", nullptr);
  EXPECT_EQ(wait_policies(child_environment({})), (std::vector<std::string>{"OMP_WAIT_POLICY=passive"}));
}

TEST(ChildEnvironment, TheUsersWaitPolicyIsKept) {
  ScopedEnv active("OMP_WAIT_POLICY", "active");
  EXPECT_EQ(wait_policies(child_environment({})), (std::vector<std::string>{"OMP_WAIT_POLICY=active"}));
}

TEST(ChildEnvironment, AnExplicitSettingWins) {
  ScopedEnv unset("OMP_WAIT_POLICY", nullptr);
  EXPECT_EQ(wait_policies(child_environment({{"OMP_WAIT_POLICY", "active"}})),
            (std::vector<std::string>{"OMP_WAIT_POLICY=active"}));
}
