#pragma once
// The tanh-squashed diagonal Gaussian policy head of SAC (SB3's SquashedDiagGaussianDistribution):
// the actor network outputs 2A rows per sample, the means then the log standard deviations (clamped
// to [log_std_min, log_std_max]); an action is a = tanh(mean + std * noise) and its log-density is
// sum_i [log N(noise_i) - log std_i] - sum_i log(1 - a_i^2 + 1e-6).
// Buffers are sized once for (A, batch); sample() and backward() allocate nothing.

#include <Eigen/Core>

namespace dsrl::nn {

struct SquashedGaussianOptions {
  double log_std_min = -20.0;  // SB3's LOG_STD_MIN
  double log_std_max = 2.0;    // SB3's LOG_STD_MAX
};

template <class T>
class SquashedGaussian {
 public:
  using Matrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
  using Vector = Eigen::Matrix<T, Eigen::Dynamic, 1>;

  /// @throws InvalidArgument if action_dim or batch < 1 or log_std_min > log_std_max.
  SquashedGaussian(int action_dim, int batch, SquashedGaussianOptions options = {});

  int action_dim() const { return action_dim_; }
  int batch() const { return batch_; }

  /// Reparameterised sample from head (2A x batch) with noise (A x batch) of standard normals.
  /// Fills action() and log_prob(); keeps what backward() needs.
  /// @throws InvalidArgument on mismatched shapes.
  void sample(const Matrix& head, const Matrix& noise);

  /// dLoss/dHead (2A x batch) of the last sample(), from dLoss/dAction (A x batch; null means zero)
  /// and dLoss/dLogProb (batch).
  /// @throws InvalidArgument on mismatched shapes.
  void backward(const Matrix* d_action, const Vector& d_log_prob, Matrix& d_head) const;

  const Matrix& action() const { return action_; }
  const Vector& log_prob() const { return log_prob_; }

  /// The deterministic action tanh(mean) of each column of head (2A x n) into action (A x n).
  /// @throws InvalidArgument on mismatched shapes.
  static void mean_action(const Eigen::Ref<const Matrix>& head, Eigen::Ref<Matrix> action);

 private:
  int action_dim_, batch_;
  T log_std_min_, log_std_max_;
  Matrix log_std_;    // clamped
  Matrix inside_;     // 1 where the clamp let the gradient through, else 0
  Matrix std_noise_;  // std * noise
  Matrix action_;
  Vector log_prob_;
  mutable Matrix work_;  // per-element terms, reused by sample() and backward()
};

}  // namespace dsrl::nn
