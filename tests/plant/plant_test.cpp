#include "dsrl/plant/plant.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "dsrl/core/error.h"

namespace dsrl::plant {
namespace {

Vector v(std::initializer_list<double> values) { return make_vector(values); }

Matrix dc_motor_A() {
  Matrix A(3, 3);
  A << 0, 1, 0, 0, -10, 1, 0, -0.02, -2;
  return A;
}
Matrix dc_motor_B() { return Matrix(v({0, 0, 2})); }

// Reference: torch.linalg.matrix_exp of [[A, B], [0, 0]] * 0.1 in float64, computed outside dsrl
// (A from J=0.01, b=0.1, K=0.01, R=1, L=0.5: -b/J=-10, K/J=1, -K/L=-0.02, -R/L=-2, 1/L=2).
TEST(LinearPlant, DcMotorZeroOrderHoldMatchesIndependentMatrixExponential) {
  const LinearPlant motor(dc_motor_A(), dc_motor_B(), 0.1, LinearPlant::Time::continuous);
  Matrix expected_Ad(3, 3);
  expected_Ad << 1.0, 0.06321009237760455, 0.0034277685903055253, 0.0, 0.3678305208521487,
      0.0563545551969935, 0.0, -0.0011270911039398695, 0.8186669624280966;
  const Vector expected_Bd = v({0.0002509712007332898, 0.00685553718061105, 0.1812644822000974});
  EXPECT_LT((motor.Ad() - expected_Ad).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((motor.Bd() - expected_Bd).cwiseAbs().maxCoeff(), 1e-12);

  Vector x = v({0.3, -0.5, 2.0}), next(3);
  for (double u : {1.0, -3.0, 10.0}) {
    ASSERT_EQ(motor.step(x, v({u}), next), StepStatus::ok);
    x = next;
  }
  const Vector expected = v({0.2863514714013297, 0.14328002489428804, 2.586683492756804});
  EXPECT_LT((x - expected).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(LinearPlant, DiscreteTimeMatricesAreUsedAsGiven) {
  Matrix A(2, 2);
  A << 1, 1, 0, 1;
  const LinearPlant plant(A, Matrix(v({0, 1})), 0.5, LinearPlant::Time::discrete);
  Vector next(2);
  plant.step(v({1, 2}), v({3}), next);
  EXPECT_DOUBLE_EQ(next[0], 3.0);
  EXPECT_DOUBLE_EQ(next[1], 5.0);
}

TEST(LinearPlant, RejectsBadShapes) {
  EXPECT_THROW(LinearPlant(Matrix::Zero(2, 3), Matrix::Zero(2, 1), 0.1,
                           LinearPlant::Time::continuous), InvalidArgument);
  EXPECT_THROW(LinearPlant(Matrix::Zero(2, 2), Matrix::Zero(3, 1), 0.1,
                           LinearPlant::Time::continuous), InvalidArgument);
  EXPECT_THROW(LinearPlant(Matrix::Zero(2, 2), Matrix::Zero(2, 1), 0.0,
                           LinearPlant::Time::continuous), InvalidArgument);
}

TEST(Plant, StepChecksSizesAndFiniteness) {
  const LinearPlant motor(dc_motor_A(), dc_motor_B(), 0.1, LinearPlant::Time::continuous);
  Vector next(3);
  EXPECT_THROW(motor.step(v({0, 0}), v({0}), next), InvalidArgument);
  EXPECT_THROW(motor.step(v({0, 0, 0}), v({0, 0}), next), InvalidArgument);
  EXPECT_THROW(motor.step(v({0, NAN, 0}), v({0}), next), InvalidArgument);
}

// Reference: x0 and the five actions below integrated in Python with RK4 at 4000 sub-steps per
// period (converged to ~1e-12); ours uses 4 sub-steps as the built-in attitude task does (docs/TASKS.md).
const std::vector<Vector>& attitude_actions() {
  static const std::vector<Vector> actions = {v({1, -0.5, 0.2}), v({-2, 1, 0}), v({0.5, 0.5, -1}),
                                              v({0, -2, 2}), v({1.5, 0, -0.5})};
  return actions;
}
const Vector attitude_x0 = v({0.5, -0.3, 0.2, 0.4, -0.6, 0.1});
const Vector attitude_after_five = v({0.5189306821475741, -0.4034745748678695, 0.1045600719497157,
                                      0.5631719837579162, -0.6326413635121891, 0.21908790391673336});

TEST(AttitudePlant, FiveStepsMatchConvergedReference) {
  const AttitudePlant plant(0.1, 4);
  Vector x = attitude_x0, next(6);
  for (const Vector& u : attitude_actions()) {
    ASSERT_EQ(plant.step(x, u, next), StepStatus::ok);
    x = next;
  }
  EXPECT_LT((x - attitude_after_five).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(AttitudePlant, EscapeToInfinityIsReportedNotPropagated) {
  const AttitudePlant plant(0.1, 4);
  Vector x = Vector::Constant(6, 1e3), next(6);
  EXPECT_EQ(plant.step(x, v({2, 2, 2}), next), StepStatus::diverged);
}

TEST(ExpressionOdePlant, AttitudeExpressionsAgreeWithHandWrittenPlant) {
  const AttitudePlant coded(0.1, 4);
  const ExpressionOdePlant parsed(AttitudePlant::rhs_expressions(), 3, 0.1, 4);
  const auto copy = parsed.clone();
  Vector a = attitude_x0, b = attitude_x0, c = attitude_x0, next(6);
  for (const Vector& u : attitude_actions()) {
    coded.step(a, u, next);
    a = next;
    parsed.step(b, u, next);
    b = next;
    copy->step(c, u, next);
    c = next;
  }
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((a - c).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(ExpressionOdePlant, HarmonicOscillatorMatchesClosedForm) {
  // x1' = x2, x2' = -x1 + u1 with u = 0: x1(t) = cos t from (1, 0).
  const ExpressionOdePlant plant({"x2", "-x1 + u1"}, 1, 0.1, 10);
  Vector x = v({1, 0}), next(2);
  for (int k = 0; k < 10; ++k) {
    plant.step(x, v({0}), next);
    x = next;
  }
  EXPECT_NEAR(x[0], std::cos(1.0), 1e-9);
  EXPECT_NEAR(x[1], -std::sin(1.0), 1e-9);
}

TEST(ExpressionOdePlant, StepsPlantsWithMoreStatesThanAStackBuffer) {
  // x_i' = -x_i: one RK4 step of h = 0.1 multiplies each state by 1 - h + h^2/2 - h^3/6 + h^4/24.
  for (int n : {16, 17, 40}) {
    std::vector<std::string> rhs;
    for (int i = 1; i <= n; ++i) rhs.push_back("-x" + std::to_string(i));
    const ExpressionOdePlant plant(rhs, 1, 0.1, 1);
    Vector x = Vector::LinSpaced(n, 1.0, 2.0), next(n);
    ASSERT_EQ(plant.step(x, v({0}), next), StepStatus::ok);
    const double h = 0.1, factor = 1 - h + h * h / 2 - h * h * h / 6 + h * h * h * h / 24;
    for (int i = 0; i < n; ++i) EXPECT_NEAR(next[i], factor * x[i], 1e-15) << "n = " << n;
  }
}

TEST(ExpressionOdePlant, RejectsUnknownVariablesAndSyntaxErrors) {
  try {
    ExpressionOdePlant({"x2", "x3 + u1"}, 1, 0.1, 4);
    FAIL() << "expected an error";
  } catch (const InvalidArgument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("plant.rhs[2]"), std::string::npos) << message;
    EXPECT_NE(message.find("x3"), std::string::npos) << message;
    // The symbols that do exist are listed: the states, the inputs and muparser's functions.
    EXPECT_NE(message.find("known symbols: u1, x1, x2; functions "), std::string::npos) << message;
    EXPECT_NE(message.find("sin"), std::string::npos) << message;
    EXPECT_NE(message.find("_pi"), std::string::npos) << message;
  }
  EXPECT_THROW(ExpressionOdePlant({"x1 +* 2"}, 1, 0.1, 4), InvalidArgument);
  EXPECT_THROW(ExpressionOdePlant({"x1"}, 1, 0.1, 0), InvalidArgument);
}

TEST(PendulumPlant, MatchesGymnasiumUpdateByHand) {
  // Gymnasium: thdot' = thdot + (3g/(2l) sin th + 3/(m l^2) u) dt; th' = th + thdot' dt.
  const PendulumPlant pendulum;
  Vector next(2);
  pendulum.step(v({1.0, 0.5}), v({1.5}), next);
  const double thdot = 0.5 + (15.0 * std::sin(1.0) + 3.0 * 1.5) * 0.05;
  EXPECT_NEAR(next[1], thdot, 1e-15);
  EXPECT_NEAR(next[0], 1.0 + thdot * 0.05, 1e-15);
  // Torque is clipped to 2 and speed to 8.
  pendulum.step(v({0.0, 7.9}), v({100.0}), next);
  EXPECT_DOUBLE_EQ(next[1], 8.0);
  EXPECT_NEAR(PendulumPlant::cost(v({0.0, 0.0}), 100.0), 0.001 * 4.0, 1e-15);
  EXPECT_NEAR(PendulumPlant::cost(v({1.0, 2.0}), 1.0), 1.0 + 0.4 + 0.001, 1e-15);
  EXPECT_NEAR(PendulumPlant::wrap_angle(3 * std::numbers::pi / 2), -std::numbers::pi / 2, 1e-12);
}

TEST(ChainPlant, StaysMovesAndAbsorbs) {
  const ChainPlant chain(3);
  Vector next(1);
  chain.step(v({0}), v({0}), next);
  EXPECT_EQ(next[0], 0.0);
  chain.step(v({2}), v({1}), next);
  EXPECT_EQ(next[0], 3.0);
  chain.step(v({3}), v({1}), next);
  EXPECT_EQ(next[0], 3.0);
  EXPECT_THROW(ChainPlant(0), InvalidArgument);
}

}  // namespace
}  // namespace dsrl::plant
