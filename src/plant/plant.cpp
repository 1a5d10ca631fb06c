#include "dsrl/plant/plant.h"

#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <unsupported/Eigen/MatrixFunctions>

#include "dsrl/core/error.h"

namespace dsrl::plant {

Plant::Plant(int state_dim, int action_dim, double dt)
    : state_dim_(state_dim), action_dim_(action_dim), dt_(dt) {
  require(state_dim >= 1, fmt::format("plant: state dimension must be >= 1 (got {})", state_dim));
  require(action_dim >= 1, fmt::format("plant: action dimension must be >= 1 (got {})", action_dim));
  require(std::isfinite(dt) && dt > 0, fmt::format("plant: dt must be > 0 (got {})", dt));
}

StepStatus Plant::step(const Eigen::Ref<const Vector>& x, const Eigen::Ref<const Vector>& u,
                       Eigen::Ref<Vector> x_next) const {
  require(x.size() == state_dim_,
          "plant step: state has {} entries, expected {}", x.size(), state_dim_);
  require(u.size() == action_dim_,
          "plant step: action has {} entries, expected {}", u.size(), action_dim_);
  require(x_next.size() == state_dim_,
          "plant step: output has {} entries, expected {}", x_next.size(), state_dim_);
  require(x.allFinite(), "plant step: state is not finite");
  require(u.allFinite(), "plant step: action is not finite");
  do_step(x, u, x_next);
  return x_next.allFinite() ? StepStatus::ok : StepStatus::diverged;
}

// ---------------------------------------------------------------------------------------------

LinearPlant::LinearPlant(Matrix A, Matrix B, double dt, Time time)
    : Plant(static_cast<int>(A.rows()), static_cast<int>(B.cols()), dt),
      A_(std::move(A)),
      B_(std::move(B)),
      time_(time) {
  require(A_.rows() == A_.cols(),
          fmt::format("linear plant: A must be square (got {}x{})", A_.rows(), A_.cols()));
  require(B_.rows() == A_.rows(), fmt::format("linear plant: B has {} rows but A has {}",
                                              B_.rows(), A_.rows()));
  require(A_.allFinite() && B_.allFinite(), "linear plant: A and B must be finite");
  if (time_ == Time::discrete) {
    Ad_ = A_;
    Bd_ = B_;
    return;
  }
  // Zero-order hold: exp([[A, B], [0, 0]] dt) = [[Ad, Bd], [0, I]].
  const Eigen::Index n = A_.rows(), m = B_.cols();
  Matrix augmented = Matrix::Zero(n + m, n + m);
  augmented.topLeftCorner(n, n) = A_ * dt;
  augmented.topRightCorner(n, m) = B_ * dt;
  const Matrix transition = augmented.exp();
  Ad_ = transition.topLeftCorner(n, n);
  Bd_ = transition.topRightCorner(n, m);
}

void LinearPlant::do_step(const Eigen::Ref<const Vector>& x, const Eigen::Ref<const Vector>& u,
                          Eigen::Ref<Vector> x_next) const {
  x_next.noalias() = Ad_ * x;
  x_next.noalias() += Bd_ * u;
}

// ---------------------------------------------------------------------------------------------

OdePlant::OdePlant(int state_dim, int action_dim, double dt, int substeps)
    : Plant(state_dim, action_dim, dt), substeps_(substeps) {
  require(substeps >= 1, fmt::format("ode plant: substeps must be >= 1 (got {})", substeps));
}

namespace {

// Classic RK4 over `substeps` sub-steps, with work vectors of type Work.
template <class Work>
void rk4(const OdePlant& plant, const Eigen::Ref<const Vector>& x, const Eigen::Ref<const Vector>& u,
         Eigen::Ref<Vector> x_next) {
  const int n = plant.state_dim();
  Work k1(n), k2(n), k3(n), k4(n), probe(n);
  const double h = plant.dt() / plant.substeps();
  x_next = x;
  for (int s = 0; s < plant.substeps(); ++s) {
    plant.rhs(x_next, u, k1);
    probe = x_next + 0.5 * h * k1;
    plant.rhs(probe, u, k2);
    probe = x_next + 0.5 * h * k2;
    plant.rhs(probe, u, k3);
    probe = x_next + h * k3;
    plant.rhs(probe, u, k4);
    x_next += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    if (!x_next.allFinite()) return;  // escaped: reported by step() as diverged
  }
}

}  // namespace

void OdePlant::do_step(const Eigen::Ref<const Vector>& x, const Eigen::Ref<const Vector>& u,
                       Eigen::Ref<Vector> x_next) const {
  // Small fixed-size work vectors on the stack for the common dimensions avoid heap traffic; a
  // larger plant (a task file may have any number of states) pays for heap ones.
  constexpr int kMaxStack = 16;
  if (state_dim() <= kMaxStack) {
    rk4<Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxStack, 1>>(*this, x, u, x_next);
  } else {
    rk4<Vector>(*this, x, u, x_next);
  }
}

// ---------------------------------------------------------------------------------------------

AttitudePlant::AttitudePlant(double dt, int substeps) : OdePlant(6, 3, dt, substeps) {}

void AttitudePlant::rhs(const Eigen::Ref<const Vector>& x, const Eigen::Ref<const Vector>& u,
                        Eigen::Ref<Vector> xdot) const {
  const double w1 = x[0], w2 = x[1], w3 = x[2], p1 = x[3], p2 = x[4], p3 = x[5];
  const double xi = p1 * p1 + p2 * p2 + p3 * p3;
  xdot[0] = 0.25 * (u[0] + w2 * w3);
  xdot[1] = 0.5 * (u[1] - 3.0 * w1 * w3);
  xdot[2] = u[2] + 2.0 * w1 * w2;
  xdot[3] = 0.5 * (w2 * (xi - p3) + w3 * (xi + p2) + w1 * (xi + 1.0));
  xdot[4] = 0.5 * (w1 * (xi + p3) + w3 * (xi - p1) + w2 * (xi + 1.0));
  xdot[5] = 0.5 * (w1 * (xi - p2) + w2 * (xi + p1) + w3 * (xi + 1.0));
}

std::vector<std::string> AttitudePlant::rhs_expressions() {
  const std::string xi = "(x4^2 + x5^2 + x6^2)";
  return {
      "0.25*(u1 + x2*x3)",
      "0.5*(u2 - 3*x1*x3)",
      "u3 + 2*x1*x2",
      fmt::format("0.5*(x2*({0} - x6) + x3*({0} + x5) + x1*({0} + 1))", xi),
      fmt::format("0.5*(x1*({0} + x6) + x3*({0} - x4) + x2*({0} + 1))", xi),
      fmt::format("0.5*(x1*({0} - x5) + x2*({0} + x4) + x3*({0} + 1))", xi),
  };
}

// ---------------------------------------------------------------------------------------------

PendulumPlant::PendulumPlant() : Plant(2, 1, 0.05) {}

double PendulumPlant::wrap_angle(double angle) {
  // Gymnasium's angle_normalize: ((x + pi) % (2 pi)) - pi with Python's floored modulo.
  const double two_pi = 2.0 * std::numbers::pi;
  double shifted = std::fmod(angle + std::numbers::pi, two_pi);
  if (shifted < 0) shifted += two_pi;
  return shifted - std::numbers::pi;
}

double PendulumPlant::cost(const Eigen::Ref<const Vector>& x, double u) {
  const double torque = std::clamp(u, -kMaxTorque, kMaxTorque);
  const double angle = wrap_angle(x[0]);
  return angle * angle + 0.1 * x[1] * x[1] + 0.001 * torque * torque;
}

void PendulumPlant::do_step(const Eigen::Ref<const Vector>& x, const Eigen::Ref<const Vector>& u,
                            Eigen::Ref<Vector> x_next) const {
  constexpr double kMass = 1.0, kLength = 1.0;
  const double torque = std::clamp(u[0], -kMaxTorque, kMaxTorque);
  const double speed =
      x[1] + (3.0 * kGravity / (2.0 * kLength) * std::sin(x[0]) +
              3.0 / (kMass * kLength * kLength) * torque) * dt();
  const double clipped = std::clamp(speed, -kMaxSpeed, kMaxSpeed);
  x_next[0] = wrap_angle(x[0] + clipped * dt());
  x_next[1] = clipped;
}

// ---------------------------------------------------------------------------------------------

ChainPlant::ChainPlant(int length) : Plant(1, 1, 1.0), length_(length) {
  require(length >= 1, fmt::format("chain: length must be >= 1 (got {})", length));
}

void ChainPlant::do_step(const Eigen::Ref<const Vector>& x, const Eigen::Ref<const Vector>& u,
                         Eigen::Ref<Vector> x_next) const {
  // Action 0 stays, anything >= 0.5 moves one state on; the last state absorbs.
  const double move = u[0] >= 0.5 ? 1.0 : 0.0;
  x_next[0] = std::min(static_cast<double>(length_), std::round(x[0]) + move);
}

}  // namespace dsrl::plant
