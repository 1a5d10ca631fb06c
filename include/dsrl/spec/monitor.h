#pragma once
// Online STL monitor: after each new sample, the robustness at t = 0 of the prefix s_0..s_t read
// as the whole trace (evaluate.h's semantics with windows cut at the prefix's end). This is the
// dense STL reward of DESIGN.md §2: r_t = monitor.update(s_t).
//
// Cost. Everything is allocated by the constructor; reset() and update() never allocate. Once
// the prefix reaches the formula's horizon its value is final and update() only counts. Before
// that, each node works on the times its parent needs: a temporal operator whose operand has no
// temporal operator costs O(1) per step when nothing temporal is above it (e.g. the reward's
// F[1,T](..) & G[1,T](..)) and O(min(b, window of its parent)) when nested inside one; an F/G
// over a temporal operand sweeps its window with a monotone deque (O(b) per step), a U over a
// temporal operand rescans (O(b) per time it is needed). See docs/STL.md.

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
