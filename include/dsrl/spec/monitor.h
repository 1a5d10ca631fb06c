#pragma once
// Online STL monitor: after each new sample, the robustness at t = 0 of the prefix s_0..s_t read
// as the whole trace (evaluate.h's semantics with windows cut at the prefix's end). This is the
// dense STL reward (docs/STL.md): r_t = monitor.update(s_t).
//
// Cost. Everything is allocated by the constructor; reset() and update() never allocate. Once
// the prefix reaches the formula's horizon its value is final and update() only counts. Before
// that, each node updates only its "open" entries: the times its parents need whose value can
// still change (t + its horizon >= the newest sample). Per step, with h the operand's horizon:
//  - boolean operators, comparisons, X, Y, rise, fall: O(1) per open entry.
//  - F/G over an operand without temporal operators (h = 0): O(1) per open entry, by folding the
//    new operand value into a running extremum. At the top level (no temporal operator above) a
//    node has one entry, so the reward's F[1,T](..) & G[1,T](..) costs O(1) per step for any T.
//  - F/G over a temporal operand: O(1) per open entry for the operand values that are final plus
//    a monotone-deque sweep over the operand's h open values: O(entries + h).
//  - O/H (bounded or not) whose window holds only final operand values (h <= a): O(1) amortized
//    per step (one new entry a step; a monotone deque or a running extremum kept across steps).
//    Otherwise as F/G over a temporal operand: O(entries + h).
//  - U over non-temporal operands: O(1) per open entry; over temporal ones a rescan of the window,
//    O(b) per open entry.
//  - S whose window holds only final values (the node's horizon is 0): O(1) amortized per step,
//    bounded or not; unbounded S otherwise: O(h) per step; bounded S otherwise: a rescan of the
//    window, O(b) per open entry (as U).
// Open entries of a node nested under temporal operators number at most min(its horizon + 1,
// the span of times its parents need); see docs/STL.md.

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "dsrl/spec/evaluate.h"
#include "dsrl/spec/formula.h"

namespace dsrl::spec {

struct MonitorOptions {
  /// > 0 caps the number of samples of one trace (buffers are sized for min(max_length,
  /// horizon + 1) samples); 0 means no cap.
  int max_length = 0;
  Semantics semantics = Semantics::Paper;
  /// Seconds between samples expected by update(time, sample); 0: not checked.
  double sampling_period = 0.0;
  /// A gap between two time stamps further than sampling_tolerance * sampling_period from the
  /// period counts as a sampling violation (RTAMT's default: 0.1).
  double sampling_tolerance = 0.1;
};

class OnlineMonitor {
 public:
  /// @throws InvalidArgument if max_length < 0 or the buffers would need more than
  ///   kMaxMonitorCells cells (give a max_length then).
  explicit OnlineMonitor(const Formula& formula, int max_length = 0);
  /// @throws InvalidArgument as above, or if sampling_period is negative or not finite, or
  ///   sampling_tolerance is not in [0, 1).
  OnlineMonitor(const Formula& formula, const MonitorOptions& options);

  /// Starts a new trace. Does not allocate.
  void reset();

  /// Appends sample s_t (values indexed like the formula's signals; extra values are ignored)
  /// and returns the robustness of s_0..s_t. Does not allocate.
  /// @throws InvalidArgument if the sample is shorter than max_signal_index() + 1, or the trace
  ///   would exceed max_length.
  double update(std::span<const double> sample);

  /// The same for a time-stamped sample (seconds), as RTAMT's update(time, values): the time
  /// must be finite and after that of the previous time-stamped sample of this trace; with a
  /// sampling period, a gap off the period by more than the tolerance is counted in
  /// sampling_violations() (not an error). Time stamps do not change the result: the steps are
  /// the samples.
  /// @throws InvalidArgument as update(sample), or on a time that is not finite or not increasing.
  double update(double time, std::span<const double> sample);

  /// Robustness of the prefix seen so far. @throws InvalidArgument before the first update().
  double value() const;

  /// Samples seen since construction or reset().
  int length() const;
  int horizon() const;
  /// Gaps between time stamps off the sampling period since construction or reset().
  int sampling_violations() const;
  const Formula& formula() const;
  const MonitorOptions& options() const;

  /// Largest total buffer size (in cells of 4 to 16 bytes) a monitor may preallocate.
  static constexpr std::int64_t kMaxMonitorCells = std::int64_t{1} << 27;

  OnlineMonitor(const OnlineMonitor& other);
  /// Copies into this monitor's buffers: between monitors of the same formula it does not allocate.
  OnlineMonitor& operator=(const OnlineMonitor& other);
  OnlineMonitor(OnlineMonitor&&) noexcept;
  OnlineMonitor& operator=(OnlineMonitor&&) noexcept;
  ~OnlineMonitor();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The online monitor's value after each sample of a whole trace: entry t is the robustness of
/// s_0..s_t read as the whole trace (RTAMT's update() outputs, or the paper's STL reward summed).
/// @throws InvalidArgument as OnlineMonitor::update on a trace with too few signals.
std::vector<double> prefix_robustness(const Formula& formula, const Trace& trace,
                                      Semantics semantics = Semantics::Paper);

}  // namespace dsrl::spec
