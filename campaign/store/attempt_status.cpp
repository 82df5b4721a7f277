#include "campaign/store/attempt_status.hpp"

#include <array>
#include <utility>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::campaign {

namespace {

constexpr std::array<std::pair<AttemptStatus, const char*>, 9> kNames = {{
    {AttemptStatus::Running, "running"},
    {AttemptStatus::Ok, "ok"},
    {AttemptStatus::Diverged, "diverged"},
    {AttemptStatus::Failed, "failed"},
    {AttemptStatus::Crashed, "crashed"},
    {AttemptStatus::Timeout, "timeout"},
    {AttemptStatus::Nonfinite, "nonfinite"},
    {AttemptStatus::Lost, "lost"},
    {AttemptStatus::Cancelled, "cancelled"},
}};

}  // namespace

const char* to_string(AttemptStatus s) {
  for (const auto& [status, name] : kNames)
    if (status == s) return name;
  return "?";
}

AttemptStatus parse_attempt_status(std::string_view text) {
  for (const auto& [status, name] : kNames)
    if (text == name) return status;
  throw Error(fmt::format("'{}' is not an attempt status (running, ok, diverged, failed, crashed, timeout, nonfinite, lost, "
                          "cancelled)",
                          text));
}

}  // namespace lpbf::campaign
