#pragma once
// Offline quantitative semantics of STL (paper Eq. 5) on a whole recorded trace.
//
//   rho(f < d, t) = d - f(s_t)  (<= the same; > and >= the negation: f - d)
//   rho(!phi) = -rho(phi)   rho(a & b) = min   rho(a | b) = max   rho(a -> b) = max(-rho(a), rho(b))
//   rho(F[a,b] phi, t) = max over t' in [t+a, t+b] of rho(phi, t');  G the same with min
//   rho(phi1 U[a,b] phi2, t) = max over t' in [t+a, t+b] of
//                              min(rho(phi2, t'), min over t'' in [t, t'] of rho(phi1, t''))
//
// Windows that run past the end of the trace are cut to the samples there are: F (and U) over no
// sample is -inf, G over none +inf. A NaN predicate value (e.g. sqrt of a negative number) makes
// every window that contains it NaN, whatever the other values.

#include <span>
#include <vector>

#include "dsrl/spec/formula.h"

namespace dsrl::spec {

/// A finite trace: row t is the sample s_t, column i the signal with index i.
class Trace {
 public:
  /// `values` is row-major, steps x signals. @throws InvalidArgument if signals < 1 or the size
  /// is not a multiple of `signals`.
  Trace(int signals, std::vector<double> values);

  int steps() const { return steps_; }
  int signals() const { return signals_; }
  std::span<const double> row(int t) const;
  double at(int t, int signal) const { return row(t)[static_cast<std::size_t>(signal)]; }
  std::span<const double> values() const { return values_; }

 private:
  int signals_;
  int steps_;
  std::vector<double> values_;
};

/// rho(formula, trace, t).
/// @throws InvalidArgument if t is not in [0, steps) or the formula uses a signal index >= signals().
double robustness(const Formula& formula, const Trace& trace, int t = 0);

/// rho(formula, trace, t) for every t in [0, steps). Same checks as robustness().
std::vector<double> robustness_signal(const Formula& formula, const Trace& trace);

}  // namespace dsrl::spec
