#pragma once
// Adam exactly as PyTorch 1.x defines it (no weight decay, no AMSGrad): the bias corrections are
// computed in double each step, the update is one vectorised pass over the parameter span.

#include <Eigen/Core>
#include <cstdint>
#include <span>

namespace dsrl::nn {

struct AdamOptions {
  double lr = 3e-4;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
};

template <class T>
class Adam {
 public:
  /// @throws InvalidArgument if size < 0 or an option is out of range (lr <= 0, betas outside [0,
  /// 1)).
  Adam(Eigen::Index size, AdamOptions options = {});

  /// params -= step computed from grad; both spans must have size().
  /// @throws InvalidArgument on a size mismatch.
  void step(std::span<T> params, std::span<const T> grad);

  Eigen::Index size() const { return m_.size(); }
  const AdamOptions& options() const { return options_; }
  void set_lr(double lr);
  std::int64_t steps() const { return steps_; }

  // State, for checkpoints.
  std::span<T> first_moment() { return {m_.data(), static_cast<std::size_t>(m_.size())}; }
  std::span<T> second_moment() { return {v_.data(), static_cast<std::size_t>(v_.size())}; }
  std::span<const T> first_moment() const {
    return {m_.data(), static_cast<std::size_t>(m_.size())};
  }
  std::span<const T> second_moment() const {
    return {v_.data(), static_cast<std::size_t>(v_.size())};
  }
  void set_steps(std::int64_t steps);

 private:
  AdamOptions options_;
  Eigen::Array<T, Eigen::Dynamic, 1> m_, v_;
  std::int64_t steps_ = 0;
};

}  // namespace dsrl::nn
