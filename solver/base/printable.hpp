#pragma once
// Text from files and databases made safe to print on a terminal: control characters (C0, DEL,
// C1) and bytes that are not valid UTF-8 are shown as escapes, so a name cannot move the cursor,
// retitle the window or hide the rest of a line. Printable UTF-8 passes unchanged.
#include <string>
#include <string_view>

namespace lpbf {

// Everything escaped: "\n", "\t", "\r", "\e" by name, other C0 and DEL as \xNN, C1 as \u00NN,
// each byte of an invalid UTF-8 sequence as \xNN. The result is one line.
std::string printable(std::string_view text);

// The same but newlines and tabs kept, for multi-line blocks (messages, status reports).
std::string printable_lines(std::string_view text);

// True when printable(text) == text (nothing to escape).
bool is_printable(std::string_view text);

}  // namespace lpbf
