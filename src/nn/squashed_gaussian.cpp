#include "dsrl/nn/squashed_gaussian.h"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "dsrl/core/error.h"

namespace dsrl::nn {

namespace {
constexpr double kSquashEps = 1e-6;  // SB3's epsilon inside log(1 - tanh(u)^2 + eps)
}

template <class T>
SquashedGaussian<T>::SquashedGaussian(int action_dim, int batch, SquashedGaussianOptions options)
    : action_dim_(action_dim), batch_(batch) {
  require(action_dim >= 1, "SquashedGaussian: action_dim must be >= 1, got {}", action_dim);
  require(batch >= 1, "SquashedGaussian: batch must be >= 1, got {}", batch);
  require(options.log_std_min <= options.log_std_max,
          "SquashedGaussian: log_std_min {} > log_std_max {}", options.log_std_min,
          options.log_std_max);
  log_std_min_ = static_cast<T>(options.log_std_min);
  log_std_max_ = static_cast<T>(options.log_std_max);
  log_std_ = inside_ = std_noise_ = action_ = work_ = Matrix::Zero(action_dim, batch);
  log_prob_ = Vector::Zero(batch);
}

template <class T>
void SquashedGaussian<T>::sample(const Matrix& head, const Matrix& noise) {
  require(head.rows() == 2 * action_dim_ && head.cols() == batch_,
          "SquashedGaussian::sample: head is {}x{}, expected {}x{}", head.rows(),
          head.cols(), 2 * action_dim_, batch_);
  require(noise.rows() == action_dim_ && noise.cols() == batch_,
          "SquashedGaussian::sample: noise is {}x{}, expected {}x{}", noise.rows(),
          noise.cols(), action_dim_, batch_);
  const int a = action_dim_;
  // Copy out of the interleaved head once, so that the element-wise work below runs on contiguous
  // A x batch arrays (vectorised even for A = 1).
  log_std_ = head.bottomRows(a);
  inside_ =
      ((log_std_.array() >= log_std_min_) && (log_std_.array() <= log_std_max_)).template cast<T>();
  log_std_ = log_std_.cwiseMax(log_std_min_).cwiseMin(log_std_max_);
  std_noise_ = log_std_.array().exp() * noise.array();
  action_ = (head.topRows(a) + std_noise_).array().tanh();
  const T half_log_2pi = static_cast<T>(0.5 * std::log(2.0 * std::numbers::pi));
  work_ = T(-0.5) * noise.array().square() - log_std_.array() - half_log_2pi -
          (T(1) - action_.array().square() + T(kSquashEps)).log();
  log_prob_ = work_.colwise().sum().transpose();
}

template <class T>
void SquashedGaussian<T>::backward(const Matrix* d_action, const Vector& d_log_prob,
                                   Matrix& d_head) const {
  require(d_log_prob.size() == batch_,
          "SquashedGaussian::backward: d_log_prob has {} values, expected {}",
          d_log_prob.size(), batch_);
  require(d_head.rows() == 2 * action_dim_ && d_head.cols() == batch_,
          "SquashedGaussian::backward: d_head has the wrong shape");
  require(
      d_action == nullptr || (d_action->rows() == action_dim_ && d_action->cols() == batch_),
      "SquashedGaussian::backward: d_action has the wrong shape");
  const int a = action_dim_;
  const auto one_minus_a2 = (T(1) - action_.array().square());
  // d(-log(1 - a^2 + eps))/du = 2 a (1 - a^2) / (1 - a^2 + eps)
  work_ = (T(2) * action_.array() * one_minus_a2 / (one_minus_a2 + T(kSquashEps))).rowwise() *
          d_log_prob.transpose().array();
  if (d_action != nullptr) work_.array() += d_action->array() * one_minus_a2;
  d_head.topRows(a) = work_;
  // u = mean + std * noise, and the Gaussian term contributes -1 per dimension to dlogp/dlog_std.
  d_head.bottomRows(a) =
      ((work_.array() * std_noise_.array()).rowwise() - d_log_prob.transpose().array()) *
      inside_.array();
}

template <class T>
void SquashedGaussian<T>::mean_action(const Eigen::Ref<const Matrix>& head,
                                      Eigen::Ref<Matrix> action) {
  require(
      head.rows() % 2 == 0 && action.rows() * 2 == head.rows() && action.cols() == head.cols(),
      "SquashedGaussian::mean_action: head {}x{} and action {}x{} do not match", head.rows(),
      head.cols(), action.rows(), action.cols());
  action = head.topRows(action.rows()).array().tanh();
}

template class SquashedGaussian<float>;
template class SquashedGaussian<double>;

}  // namespace dsrl::nn
