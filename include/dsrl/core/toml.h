#pragma once
// Parsing TOML text (task files, run configurations, sweep grids) with toml++, safely.
//
// toml++ 3.3, as Debian 12 ships it, reaches __builtin_unreachable (undefined behaviour) when it
// meets some non-ASCII characters where whitespace may stand (found by fuzzing the task loader).
// TOML 1.0 allows non-ASCII characters only inside strings and comments, so parse_toml rejects any
// outside them, with its line and column, before toml++ sees the text.

#include <string>
#include <string_view>
#include <toml++/toml.h>

namespace dsrl {

/// Parses `text`; `source` names it in messages.
/// @throws ParseError "SOURCE:LINE:COLUMN: TOML syntax error: ..." for malformed text, including a
/// non-ASCII character outside a string or a comment.
toml::table parse_toml(std::string_view text, std::string_view source);

/// `text` as a TOML basic string: in double quotes, with quotes, backslashes and control
/// characters escaped, so that parse_toml reads back exactly `text`.
std::string toml_string(std::string_view text);

}  // namespace dsrl
