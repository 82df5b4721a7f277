#pragma once
// What became of an attempt (and of a bed build). The database stores the names as text
// (attempt.status, result.status, bed.status); to_string/parse_attempt_status are the only
// place the two meet.
#include <string_view>

namespace lpbf::campaign {

enum class AttemptStatus { Running, Ok, Diverged, Failed, Crashed, Timeout, Nonfinite, Lost, Cancelled };

const char* to_string(AttemptStatus s);
// Throws lpbf::Error naming the text and the known statuses.
AttemptStatus parse_attempt_status(std::string_view text);

// Ok or diverged: the solver finished and its summary is a result of the case.
inline bool has_result(AttemptStatus s) { return s == AttemptStatus::Ok || s == AttemptStatus::Diverged; }

}  // namespace lpbf::campaign
