#pragma once
// Plants: the dynamics a controller acts on, sampled at the control period dt with the action
// held constant over the period (zero-order hold).
//
// A Plant is an immutable description. step() does not change it; an ExpressionOdePlant keeps
// scratch space for its expression evaluator, so one object must not be stepped from two threads
// at once: clone() one per thread (VecEnv does).

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "dsrl/core/sets.h"

namespace dsrl::plant {

/// What one control step produced. `diverged`: the integration produced a value that is not
/// finite; the next state must not be used (it is reported, not propagated).
enum class StepStatus { ok, diverged };

class Plant {
 public:
  virtual ~Plant() = default;

  int state_dim() const { return state_dim_; }
  int action_dim() const { return action_dim_; }
  /// Control period in seconds (1 for discrete-time plants given without a period).
  double dt() const { return dt_; }
  /// "linear", "ode", "expression-ode", "pendulum", "chain".
  virtual std::string kind() const = 0;

  /// Advances x by one control period with u held. x_next may not alias x.
  /// @throws InvalidArgument if a size is wrong or x / u is not finite.
  StepStatus step(const Eigen::Ref<const Vector>& x, const Eigen::Ref<const Vector>& u,
                  Eigen::Ref<Vector> x_next) const;

  virtual std::unique_ptr<Plant> clone() const = 0;

 protected:
  Plant(int state_dim, int action_dim, double dt);
  /// Sizes already checked; x_next does not alias x.
  virtual void do_step(const Eigen::Ref<const Vector>& x, const Eigen::Ref<const Vector>& u,
                       Eigen::Ref<Vector> x_next) const = 0;

 private:
  int state_dim_;
  int action_dim_;
  double dt_;
};

/// x' = A x + B u in continuous time, discretised exactly by the matrix exponential of
/// [[A, B], [0, 0]] dt (zero-order hold); or x_{k+1} = A x_k + B u_k given in discrete time.
class LinearPlant final : public Plant {
 public:
  enum class Time { continuous, discrete };
  /// @throws InvalidArgument if A is not square, B's rows differ from A's, a value is not
  /// finite, or dt <= 0.
  LinearPlant(Matrix A, Matrix B, double dt, Time time);

  std::string kind() const override { return "linear"; }
  std::unique_ptr<Plant> clone() const override { return std::make_unique<LinearPlant>(*this); }
  Time time() const { return time_; }
  /// The matrices as given.
  const Matrix& A() const { return A_; }
  const Matrix& B() const { return B_; }
  /// The one-period transition x_{k+1} = Ad x_k + Bd u_k.
  const Matrix& Ad() const { return Ad_; }
  const Matrix& Bd() const { return Bd_; }

 private:
  void do_step(const Eigen::Ref<const Vector>& x, const Eigen::Ref<const Vector>& u,
               Eigen::Ref<Vector> x_next) const override;
  Matrix A_, B_, Ad_, Bd_;
  Time time_;
};

/// A nonlinear plant x' = f(x, u), integrated with classic RK4 in `substeps` equal sub-steps per
/// control period. Integration stops at the first non-finite value (StepStatus::diverged).
class OdePlant : public Plant {
 public:
  int substeps() const { return substeps_; }
  /// The right-hand side at (x, u); xdot has state_dim() entries. Not checked: callers check sizes.
  virtual void rhs(const Eigen::Ref<const Vector>& x, const Eigen::Ref<const Vector>& u,
                   Eigen::Ref<Vector> xdot) const = 0;

 protected:
  /// @throws InvalidArgument if substeps < 1 or dt <= 0.
  OdePlant(int state_dim, int action_dim, double dt, int substeps);

 private:
  void do_step(const Eigen::Ref<const Vector>& x, const Eigen::Ref<const Vector>& u,
               Eigen::Ref<Vector> x_next) const override;
  int substeps_;
};

/// The ARCH-COMP 2022 AINNCS attitude-control rigid body (docs/TASKS.md): x = (w1, w2, w3, psi1,
/// psi2, psi3), u = (u0, u1, u2). It can escape to infinity in finite time.
class AttitudePlant final : public OdePlant {
 public:
  AttitudePlant(double dt, int substeps);
  std::string kind() const override { return "ode"; }
  std::unique_ptr<Plant> clone() const override { return std::make_unique<AttitudePlant>(*this); }
  void rhs(const Eigen::Ref<const Vector>& x, const Eigen::Ref<const Vector>& u,
           Eigen::Ref<Vector> xdot) const override;
  /// The right-hand sides written as expressions of x1..x6, u1..u3 (for task files).
  static std::vector<std::string> rhs_expressions();
};

/// An ODE plant whose right-hand sides are expressions of x1..xn and u1..um (muparser syntax:
/// + - * / ^, sin, cos, exp, sqrt, abs, ...).
class ExpressionOdePlant final : public OdePlant {
 public:
  /// @throws InvalidArgument naming the expression (1-based) and muparser's message if one does not
  /// parse or uses an unknown variable; if the count of expressions is not state_dim.
  ExpressionOdePlant(std::vector<std::string> expressions, int action_dim, double dt, int substeps);
  ~ExpressionOdePlant() override;
  ExpressionOdePlant(const ExpressionOdePlant& other);
  ExpressionOdePlant& operator=(const ExpressionOdePlant&) = delete;

  std::string kind() const override { return "expression-ode"; }
  std::unique_ptr<Plant> clone() const override;
  const std::vector<std::string>& expressions() const { return expressions_; }
  void rhs(const Eigen::Ref<const Vector>& x, const Eigen::Ref<const Vector>& u,
           Eigen::Ref<Vector> xdot) const override;

 private:
  struct Evaluator;
  std::vector<std::string> expressions_;
  std::unique_ptr<Evaluator> evaluator_;
};

/// Gymnasium's Pendulum-v1: state (theta, theta_dot), torque u in [-2, 2], g = 10, m = l = 1,
/// dt = 0.05, semi-implicit Euler with theta_dot clipped to [-8, 8]. theta is kept in [-pi, pi)
/// (Gymnasium leaves it unwrapped; its observation and cost only see cos, sin and the wrapped angle).
class PendulumPlant final : public Plant {
 public:
  static constexpr double kMaxSpeed = 8.0;
  static constexpr double kMaxTorque = 2.0;
  static constexpr double kGravity = 10.0;
  PendulumPlant();
  std::string kind() const override { return "pendulum"; }
  std::unique_ptr<Plant> clone() const override { return std::make_unique<PendulumPlant>(*this); }
  /// Gymnasium's cost of being at x and applying u (the reward is its negative).
  static double cost(const Eigen::Ref<const Vector>& x, double u);
  static double wrap_angle(double angle);

 private:
  void do_step(const Eigen::Ref<const Vector>& x, const Eigen::Ref<const Vector>& u,
               Eigen::Ref<Vector> x_next) const override;
};

/// The chain MDP of the paper's Fig. 2/3: states 0..length, action 0 stays, action 1 moves to the
/// next state; the last state absorbs.
class ChainPlant final : public Plant {
 public:
  /// @throws InvalidArgument if length < 1.
  explicit ChainPlant(int length);
  std::string kind() const override { return "chain"; }
  std::unique_ptr<Plant> clone() const override { return std::make_unique<ChainPlant>(*this); }
  int length() const { return length_; }

 private:
  void do_step(const Eigen::Ref<const Vector>& x, const Eigen::Ref<const Vector>& u,
               Eigen::Ref<Vector> x_next) const override;
  int length_;
};

/// The predicate g of a set {x : g(x) <= 0} written as a muparser expression of x1..x_state_dim
/// (the syntax of ODE right-hand sides). The result may be shared between threads: each
/// evaluation takes a parser of its own from a small pool.
/// @throws InvalidArgument naming `what`, the text and muparser's message if the text does not
/// parse, uses a symbol other than x1..x_state_dim and muparser's functions and constants, or
/// gives more than one value (a comma list).
std::shared_ptr<const StatePredicate> parse_state_predicate(const std::string& text, int state_dim,
                                                            std::string_view what);

}  // namespace dsrl::plant
