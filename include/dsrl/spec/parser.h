#pragma once
// Reading STL formulas: the paper's notation and RTAMT's words (grammar in docs/STL.md).
//
//   F[0,15](x1 > 2) & G[0,15](sqrt((x1-1.57)^2 + x2^2 + x3^2) > 0.2)
//   always[0:2](eventually[0:1](x1 > 1.5))        (x2 < 1) U[1,3] (x1 > 2.5)
//   !(x1 > 0) | x2 <= 1        x1 > 0 -> F[0,3](x2 > 0)        not / and / or / implies / until
//
// Precedence, tightest first: arithmetic, comparison, prefix operators (!, not, F, G,
// eventually, always), U/until (right-associative), &, |, -> (right-associative). Signals are
// real-valued: a bare signal is not a formula (write `a > 0`, not `a`).

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dsrl/spec/formula.h"

namespace dsrl::spec {

/// Parses `text`, resolving each signal name to its index in `signal_names`.
/// @throws ParseError (line 1 unless the text has several lines, 1-based column) whose message
///   starts with "column N: " and says what was expected there, or names an unknown signal.
/// @throws InvalidArgument if a signal name is not an identifier, is a reserved word (not, and,
///   or, implies, until, eventually, always, abs, sqrt, min, max) or appears twice.
Formula parse_formula(std::string_view text, std::span<const std::string> signal_names);

/// @throws InvalidArgument naming the first name that is not an identifier, is a reserved word or
///   repeats an earlier one (the rules parse_formula applies).
void check_signal_names(std::span<const std::string> signal_names);

/// The names x1..xn of a task's state, as the built-in and TOML tasks name their signals.
std::vector<std::string> state_signal_names(int dimension);

}  // namespace dsrl::spec
