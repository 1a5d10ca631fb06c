#include "dsrl/agent/sparse_gp.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <vector>

#include "dsrl/core/error.h"
#include "dsrl/core/random.h"

namespace dsrl::agent {
namespace {

SparseGpConfig config_3d(int budget) {
  SparseGpConfig c;
  c.input_dim = 3;
  c.length_scale = 0.7;
  c.signal_variance = 2.0;
  c.noise_variance = 0.05;
  c.budget = budget;
  c.novelty_tolerance = 1e-6;
  return c;
}

// The exact GP posterior by a dense solve of (K + s2 I).
struct DenseGp {
  Matrix X;  // one column per input
  Vector weights;
  Eigen::LDLT<Matrix> ldlt;
  const SparseGp* kernel_source;

  DenseGp(const SparseGp& gp, const Matrix& inputs, const Vector& y)
      : X(inputs), kernel_source(&gp) {
    const int n = static_cast<int>(X.cols());
    Matrix K(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) K(i, j) = gp.kernel(X.col(i), X.col(j));
    K.diagonal().array() += gp.config().noise_variance;
    ldlt.compute(K);
    weights = ldlt.solve(y);
  }
  Vector kvec(const Vector& x) const {
    Vector k(X.cols());
    for (int i = 0; i < X.cols(); ++i) k[i] = kernel_source->kernel(X.col(i), x);
    return k;
  }
  double mean(const Vector& x) const { return kvec(x).dot(weights); }
  double variance(const Vector& x) const {
    const Vector k = kvec(x);
    return kernel_source->kernel(x, x) - k.dot(ldlt.solve(k));
  }
};

Matrix random_inputs(int dim, int n, Rng& rng, double low, double high) {
  Matrix X(dim, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < dim; ++i) X(i, j) = rng.uniform(low, high);
  return X;
}

TEST(SparseGp, PriorBeforeData) {
  SparseGp gp(config_3d(10));
  const Vector x = Vector::Constant(3, 0.3);
  EXPECT_EQ(gp.size(), 0);
  EXPECT_DOUBLE_EQ(gp.mean(x), 0.0);
  EXPECT_DOUBLE_EQ(gp.variance(x), 2.0);
}

TEST(SparseGp, OneObservationByHand) {
  // One observation y at x0: mean(x0) = sf2 y / (sf2 + sn2), var(x0) = sf2 sn2 / (sf2 + sn2), and
  // at distance d the kernel factor exp(-d^2 / (2 l^2)) scales the mean.
  SparseGpConfig c;
  c.input_dim = 1;
  c.length_scale = 1.0;
  c.signal_variance = 1.0;
  c.noise_variance = 0.25;
  SparseGp gp(c);
  Vector x0(1);
  x0 << 0.0;
  gp.update(x0, 2.0);
  EXPECT_NEAR(gp.mean(x0), 2.0 / 1.25, 1e-14);
  EXPECT_NEAR(gp.variance(x0), 0.25 / 1.25, 1e-14);
  Vector x1(1);
  x1 << 1.0;
  EXPECT_NEAR(gp.mean(x1), std::exp(-0.5) * 2.0 / 1.25, 1e-14);
  EXPECT_NEAR(gp.variance(x1), 1.0 - std::exp(-1.0) / 1.25, 1e-14);
}

TEST(SparseGp, EqualsDenseGpWithinBudget) {
  Rng rng(7);
  SparseGp gp(config_3d(30));
  const int n = 25;
  const Matrix X = random_inputs(3, n, rng, -1.5, 1.5);
  Vector y(n);
  for (int j = 0; j < n; ++j) {
    y[j] = std::sin(2.0 * X(0, j)) + X(1, j) * X(2, j) + 0.1 * rng.normal();
    gp.update(X.col(j), y[j]);
  }
  ASSERT_EQ(gp.size(), n);
  const DenseGp dense(gp, X, y);
  for (int trial = 0; trial < 50; ++trial) {
    const Vector x = random_inputs(3, 1, rng, -2.0, 2.0).col(0);
    EXPECT_NEAR(gp.mean(x), dense.mean(x), 1e-8);
    EXPECT_NEAR(gp.variance(x), dense.variance(x), 1e-8);
  }
  // The natural parameters themselves: alpha = (K + s2 I)^{-1} y, C = -(K + s2 I)^{-1}.
  const Matrix inverse = dense.ldlt.solve(Matrix::Identity(n, n));
  EXPECT_LT((gp.alpha() - dense.weights).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT((gp.c_matrix() + inverse).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(SparseGp, RepeatedInputsAreProjectedExactly) {
  // A repeated input has novelty 0: it is projected onto its own basis vector, which is exact, so
  // the posterior still equals the dense GP on all observations (duplicates included).
  Rng rng(11);
  SparseGp gp(config_3d(30));
  const Matrix distinct = random_inputs(3, 6, rng, -1.0, 1.0);
  Matrix X(3, 18);
  Vector y(18);
  for (int j = 0; j < 18; ++j) {
    X.col(j) = distinct.col(j % 6);
    y[j] = rng.normal();
    gp.update(X.col(j), y[j]);
  }
  EXPECT_EQ(gp.size(), 6);
  EXPECT_EQ(gp.observations(), 18);
  const DenseGp dense(gp, X, y);
  for (int trial = 0; trial < 20; ++trial) {
    const Vector x = random_inputs(3, 1, rng, -1.5, 1.5).col(0);
    EXPECT_NEAR(gp.mean(x), dense.mean(x), 1e-8);
    EXPECT_NEAR(gp.variance(x), dense.variance(x), 1e-8);
  }
}

TEST(SparseGp, BudgetIsKeptAndQStaysTheInverseGram) {
  Rng rng(3);
  SparseGpConfig c;
  c.input_dim = 1;
  c.length_scale = 0.5;
  c.noise_variance = 0.01;
  c.budget = 12;
  SparseGp gp(c);
  for (int j = 0; j < 300; ++j) {
    Vector x(1);
    x << rng.uniform(-3.0, 3.0);
    gp.update(x, std::sin(x[0]));
    ASSERT_LE(gp.size(), 12);
  }
  EXPECT_EQ(gp.size(), 12);
  // Deletion keeps Q = K_BV^{-1} exactly (it is the block inverse formula).
  const int n = gp.size();
  Matrix K(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) K(i, j) = gp.kernel(gp.basis_vector(i), gp.basis_vector(j));
  EXPECT_LT((gp.q_matrix() * K - Matrix::Identity(n, n)).cwiseAbs().maxCoeff(), 1e-6);
  // Twelve well-placed basis vectors with l = 0.5 represent sin on [-3, 3] well.
  for (double t = -2.5; t <= 2.5; t += 0.25) {
    Vector x(1);
    x << t;
    EXPECT_NEAR(gp.mean(x), std::sin(t), 0.05) << "at " << t;
    EXPECT_LT(gp.variance(x), 0.1) << "at " << t;
  }
}

TEST(SparseGp, ResetForgetsEverything) {
  SparseGp gp(config_3d(5));
  Rng rng(1);
  for (int j = 0; j < 8; ++j) gp.update(random_inputs(3, 1, rng, -1, 1).col(0), 1.0);
  gp.reset();
  EXPECT_EQ(gp.size(), 0);
  EXPECT_EQ(gp.observations(), 0);
  const Vector x = Vector::Zero(3);
  EXPECT_DOUBLE_EQ(gp.mean(x), 0.0);
  EXPECT_DOUBLE_EQ(gp.variance(x), 2.0);
  // After a reset it learns from scratch like a fresh GP.
  SparseGp fresh(config_3d(5));
  gp.update(x, 3.0);
  fresh.update(x, 3.0);
  EXPECT_DOUBLE_EQ(gp.mean(x), fresh.mean(x));
}

TEST(SparseGp, RejectsBadInput) {
  SparseGpConfig c = config_3d(5);
  c.budget = 0;
  EXPECT_THROW(SparseGp{c}, InvalidArgument);
  c = config_3d(5);
  c.length_scale = -1.0;
  EXPECT_THROW(SparseGp{c}, InvalidArgument);
  c = config_3d(5);
  c.noise_variance = 0.0;
  EXPECT_THROW(SparseGp{c}, InvalidArgument);
  SparseGp gp(config_3d(5));
  EXPECT_THROW(gp.update(Vector::Zero(2), 1.0), InvalidArgument);
  EXPECT_THROW(gp.update(Vector::Zero(3), std::nan("")), InvalidArgument);
  EXPECT_THROW(gp.mean(Vector::Zero(4)), InvalidArgument);
  Vector bad = Vector::Zero(3);
  bad[1] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(gp.update(bad, 1.0), InvalidArgument);
}

}  // namespace
}  // namespace dsrl::agent
