#pragma once
// Online STL monitor: after each new sample, the robustness at t = 0 of the prefix s_0..s_t read
// as the whole trace (evaluate.h's semantics with windows cut at the prefix's end). This is the
// dense STL reward of DESIGN.md §2: r_t = monitor.update(s_t).
//
// Cost. Everything is allocated by the constructor; reset() and update() never allocate. Once
// the prefix reaches the formula's horizon its value is final and update() only counts. Before
// that, each node updates only its "open" entries: the times its parents need whose window still
// reaches the end of the prefix. Per step, with h the operand's horizon:
//  - F/G over an operand without temporal operators (h = 0): O(1) per open entry, by folding the
//    new operand value into a running extremum. At the top level (no temporal operator above) a
//    node has one entry, so the reward's F[1,T](..) & G[1,T](..) costs O(1) per step for any T.
//  - F/G over a temporal operand: O(1) per open entry for the operand values that are final plus
//    a monotone-deque sweep over the operand's h open values: O(entries + h).
//  - U over non-temporal operands: O(1) per open entry; over temporal ones a rescan of the window,
//    O(b) per open entry.
// Open entries of a node nested under temporal operators number at most min(its horizon + 1,
// the span of times its parents need); see docs/STL.md.

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "dsrl/spec/formula.h"

namespace dsrl::spec {

class OnlineMonitor {
 public:
  /// `max_length` > 0 caps the number of samples of one trace (buffers are sized for
  /// min(max_length, horizon + 1) samples); 0 means no cap.
  /// @throws InvalidArgument if max_length < 0 or the buffers would need more than
  ///   kMaxMonitorCells doubles (give a max_length then).
  explicit OnlineMonitor(const Formula& formula, int max_length = 0);

  /// Starts a new trace. Does not allocate.
  void reset();

  /// Appends sample s_t (values indexed like the formula's signals; extra values are ignored)
  /// and returns the robustness of s_0..s_t. Does not allocate.
  /// @throws InvalidArgument if the sample is shorter than max_signal_index() + 1, or the trace
  ///   would exceed max_length.
  double update(std::span<const double> sample);

  /// Robustness of the prefix seen so far. @throws InvalidArgument before the first update().
  double value() const;

  /// Samples seen since construction or reset().
  int length() const;
  int horizon() const;
  const Formula& formula() const;

  /// Largest total buffer size (in doubles) a monitor may preallocate.
  static constexpr std::int64_t kMaxMonitorCells = std::int64_t{1} << 27;

  OnlineMonitor(const OnlineMonitor& other);
  OnlineMonitor& operator=(const OnlineMonitor& other);
  OnlineMonitor(OnlineMonitor&&) noexcept;
  OnlineMonitor& operator=(OnlineMonitor&&) noexcept;
  ~OnlineMonitor();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dsrl::spec
