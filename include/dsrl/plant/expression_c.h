#pragma once
// Task-file expressions (ODE right-hand sides, set predicates) as C99 functions that compute what
// dsrl computes: the text is parsed by muparser, as the plant and the sets parse it, and the C code
// is written from muparser's own optimised byte code, so its operations (and their rounding) are
// the ones muparser performs, with muparser's functions spelled out in <math.h> calls.

#include <string>
#include <string_view>

namespace dsrl::plant {

/// `static double NAME(const double x[state_dim], const double u[action_dim])` returning the value
/// of `text` over x1..xn (x[0]..) and u1..um (u[0]..); with action_dim == 0 the function takes x
/// alone (a set predicate). Uses only <math.h>. Compiled without floating-point contraction
/// (`-std=c99`, or `-ffp-contract=off`), it gives muparser's value bit for bit on the same libm.
/// @throws InvalidArgument naming `what` and muparser's message if the text does not parse or
/// uses an unknown symbol; if it gives more than one value; if the function name is not a C
/// identifier.
std::string expression_to_c(const std::string& text, int state_dim, int action_dim,
                            std::string_view function_name, std::string_view what);

}  // namespace dsrl::plant
