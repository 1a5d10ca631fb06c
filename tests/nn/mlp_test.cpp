#include "dsrl/nn/mlp.h"

#include <gtest/gtest.h>

#include <vector>

#include "dsrl/core/error.h"
#include "dsrl/nn/adam.h"
#include "dsrl/nn/gemm.h"
#include "dsrl/nn/squashed_gaussian.h"
#include "nn/alloc_counter.h"

namespace dsrl::nn {
namespace {

using MatD = Eigen::MatrixXd;

MatD random_matrix(Rng& rng, int rows, int cols, double scale = 1.0) {
  MatD m(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) m(i, j) = scale * rng.normal();
  return m;
}

TEST(Gemm, AllTransposeCombinationsMatchEigen) {
  Rng rng(1);
  for (int m : {1, 5, 67}) {
    for (int n : {1, 3, 100}) {
      for (int k : {1, 4, 64}) {
        const MatD a = random_matrix(rng, m, k), at = a.transpose();
        const MatD b = random_matrix(rng, k, n), bt = b.transpose();
        const MatD c0 = random_matrix(rng, m, n);
        const MatD expected = c0 + 0.5 * a * b;
        GemmScratch<double> scratch;
        scratch.reserve(m, n, k);
        for (Op oa : {Op::none, Op::transpose}) {
          for (Op ob : {Op::none, Op::transpose}) {
            MatD c = c0;
            const MatD& sa = oa == Op::none ? a : at;
            const MatD& sb = ob == Op::none ? b : bt;
            gemm<double>(oa, ob, m, n, k, 0.5, sa.data(), sa.rows(), sb.data(), sb.rows(), c.data(),
                         m, scratch);
            EXPECT_LT((c - expected).cwiseAbs().maxCoeff(), 1e-12) << m << "x" << n << "x" << k;
          }
        }
      }
    }
  }
}

TEST(Mlp, RejectsBadSizes) {
  EXPECT_THROW(Mlp<float>(0, {4}, 1), InvalidArgument);
  EXPECT_THROW(Mlp<float>(3, {0}, 1), InvalidArgument);
  EXPECT_THROW(Mlp<float>(3, {4}, 0), InvalidArgument);
  Mlp<float> net(3, {4}, 1);
  EXPECT_THROW(MlpBatch<float>(net, 0), InvalidArgument);
  MlpBatch<float> batch(net, 2);
  EXPECT_THROW(backward<float>(net, batch, nullptr, 2, 4), InvalidArgument);
  Mlp<float> other(5, {4}, 1);
  EXPECT_THROW(forward(other, batch), InvalidArgument);
}

TEST(Mlp, LayoutAndDefaultInit) {
  Mlp<float> net(3, {5, 7}, 2);
  EXPECT_EQ(net.num_params(), 5 * 4 + 7 * 6 + 2 * 8);
  EXPECT_EQ(net.bias_offset(0), 15);
  EXPECT_EQ(net.weight_offset(1), 20);
  Rng rng(3);
  net.init_default(rng);
  EXPECT_LE(net.weight(0).cwiseAbs().maxCoeff(), 1.0f / std::sqrt(3.0f));
  EXPECT_LE(net.weight(1).cwiseAbs().maxCoeff(), 1.0f / std::sqrt(5.0f));
  EXPECT_GT(net.weight(1).cwiseAbs().maxCoeff(), 0.0f);
  Rng again(3);
  Mlp<float> twin(3, {5, 7}, 2);
  twin.init_default(again);
  EXPECT_TRUE(std::equal(net.params().begin(), net.params().end(), twin.params().begin()));
}

TEST(Mlp, ForwardMatchesNaive) {
  for (Activation act : {Activation::relu, Activation::tanh}) {
    Rng rng(5);
    Mlp<double> net(4, {6, 5}, 3, act);
    net.init_default(rng);
    MlpBatch<double> batch(net, 7);
    batch.input() = random_matrix(rng, 4, 7);
    forward(net, batch);
    MatD h = batch.input();
    for (int l = 0; l < 3; ++l) {
      h = (net.weight(l) * h).colwise() + net.bias(l);
      if (l < 2) h = act == Activation::relu ? MatD(h.cwiseMax(0.0)) : MatD(h.array().tanh());
    }
    EXPECT_LT((batch.output() - h).cwiseAbs().maxCoeff(), 1e-12);
  }
}

// Loss = sum(c .* output); checks dLoss/dParams and dLoss/dInput against central differences.
void check_mlp_gradients(Activation act, int batch_size) {
  Rng rng(11);
  Mlp<double> net(5, {8, 6}, 3, act);
  net.init_default(rng);
  MlpBatch<double> batch(net, batch_size);
  const MatD x = random_matrix(rng, 5, batch_size);
  const MatD c = random_matrix(rng, 3, batch_size);
  auto loss = [&]() {
    batch.input() = x;
    forward(net, batch);
    return (batch.output().array() * c.array()).sum();
  };
  loss();
  batch.output_grad() = c;
  std::vector<double> grad(net.num_params(), 0.0);
  backward(net, batch, grad.data(), 0, 5);
  const MatD input_grad = batch.input_grad();
  const double h = 1e-6;
  for (Eigen::Index i = 0; i < net.num_params(); ++i) {
    const double saved = net.params()[i];
    net.params()[i] = saved + h;
    const double up = loss();
    net.params()[i] = saved - h;
    const double down = loss();
    net.params()[i] = saved;
    EXPECT_NEAR(grad[i], (up - down) / (2 * h), 1e-6 * (1 + std::abs(grad[i]))) << "param " << i;
  }
  MatD xp = x;
  for (int j = 0; j < batch_size; ++j) {
    for (int r = 0; r < 5; ++r) {
      auto eval = [&](double v) {
        MatD xx = x;
        xx(r, j) = v;
        batch.input() = xx;
        forward(net, batch);
        return (batch.output().array() * c.array()).sum();
      };
      const double fd = (eval(x(r, j) + h) - eval(x(r, j) - h)) / (2 * h);
      EXPECT_NEAR(input_grad(r, j), fd, 1e-6 * (1 + std::abs(fd))) << "input " << r << "," << j;
    }
  }
  // Asking for a subset of input rows gives those rows, and accumulates into the parameter
  // gradient.
  loss();
  batch.output_grad() = c;
  std::vector<double> twice = grad;
  backward(net, batch, twice.data(), 3, 5);
  EXPECT_LT(
      (batch.input_grad().middleRows(3, 2) - input_grad.middleRows(3, 2)).cwiseAbs().maxCoeff(),
      1e-12);
  for (std::size_t i = 0; i < grad.size(); ++i) EXPECT_NEAR(twice[i], 2 * grad[i], 1e-12);
}

TEST(Mlp, BackwardMatchesFiniteDifferencesRelu) { check_mlp_gradients(Activation::relu, 4); }
TEST(Mlp, BackwardMatchesFiniteDifferencesTanh) { check_mlp_gradients(Activation::tanh, 3); }

TEST(Mlp, FloatAgreesWithDouble) {
  Rng rng(2);
  Mlp<float> net(17, {64, 64}, 6);
  net.init_default(rng);
  const Mlp<double> netd = net.cast<double>();
  MlpBatch<float> batch(net, 100);
  MlpBatch<double> batchd(netd, 100);
  batchd.input() = random_matrix(rng, 17, 100);
  batch.input() = batchd.input().cast<float>();
  forward(net, batch);
  forward(netd, batchd);
  EXPECT_LT((batch.output().cast<double>() - batchd.output()).cwiseAbs().maxCoeff(), 1e-4);
  batchd.output_grad() = random_matrix(rng, 6, 100);
  batch.output_grad() = batchd.output_grad().cast<float>();
  std::vector<float> g(net.num_params(), 0.0f);
  std::vector<double> gd(net.num_params(), 0.0);
  backward(net, batch, g.data(), 0, 17);
  backward(netd, batchd, gd.data(), 0, 17);
  for (std::size_t i = 0; i < g.size(); ++i) ASSERT_NEAR(g[i], gd[i], 2e-4 * (1 + std::abs(gd[i])));
  EXPECT_LT((batch.input_grad().cast<double>() - batchd.input_grad()).cwiseAbs().maxCoeff(), 1e-4);
}

// The float path runs a packing-free AVX-512 kernel with fused epilogues where it can; check it on
// odd sizes (row tails, column tails) against double, for both activations and a row subset.
TEST(Mlp, FloatKernelOddSizesAgreeWithDouble) {
  for (Activation act : {Activation::relu, Activation::tanh}) {
    Rng rng(8);
    Mlp<float> net(37, {70, 19}, 21, act);
    net.init_default(rng);
    const Mlp<double> netd = net.cast<double>();
    MlpBatch<float> batch(net, 13);
    MlpBatch<double> batchd(netd, 13);
    batchd.input() = random_matrix(rng, 37, 13);
    batch.input() = batchd.input().cast<float>();
    forward(net, batch);
    forward(netd, batchd);
    EXPECT_LT((batch.output().cast<double>() - batchd.output()).cwiseAbs().maxCoeff(), 1e-4);
    batchd.output_grad() = random_matrix(rng, 21, 13);
    batch.output_grad() = batchd.output_grad().cast<float>();
    std::vector<float> g(net.num_params(), 0.5f);
    std::vector<double> gd(net.num_params(), 0.5);
    backward(net, batch, g.data(), 3, 36);
    backward(netd, batchd, gd.data(), 3, 36);
    for (std::size_t i = 0; i < g.size(); ++i)
      ASSERT_NEAR(g[i], gd[i], 2e-4 * (1 + std::abs(gd[i]))) << i;
    EXPECT_LT((batch.input_grad().middleRows(3, 33).cast<double>() -
               batchd.input_grad().middleRows(3, 33))
                  .cwiseAbs()
                  .maxCoeff(),
              1e-4);
  }
}

// Loss = sum(c .* action) + sum(w .* log_prob) as a function of the head, noise fixed.
TEST(SquashedGaussian, BackwardMatchesFiniteDifferences) {
  Rng rng(7);
  const int a = 2, n = 5;
  MatD head = random_matrix(rng, 2 * a, n);
  head(2, 0) = -25.0;  // below log_std_min: no gradient through the clamp
  const MatD noise = random_matrix(rng, a, n);
  const MatD c = random_matrix(rng, a, n);
  const Eigen::VectorXd w = random_matrix(rng, n, 1);
  SquashedGaussian<double> dist(a, n);
  auto loss = [&](const MatD& hd) {
    dist.sample(hd, noise);
    return (dist.action().array() * c.array()).sum() + dist.log_prob().dot(w);
  };
  loss(head);
  MatD d_head(2 * a, n);
  dist.backward(&c, w, d_head);
  const double h = 1e-6;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < 2 * a; ++i) {
      MatD up = head, down = head;
      up(i, j) += h;
      down(i, j) -= h;
      const double fd = (loss(up) - loss(down)) / (2 * h);
      EXPECT_NEAR(d_head(i, j), fd, 1e-6 * (1 + std::abs(fd))) << i << "," << j;
    }
  }
  EXPECT_EQ(d_head(2, 0), 0.0);
}

TEST(SquashedGaussian, LogProbMatchesClosedForm) {
  SquashedGaussian<double> dist(1, 1);
  MatD head(2, 1);
  head << 0.3, -0.7;
  MatD noise(1, 1);
  noise << 0.4;
  dist.sample(head, noise);
  const double s = std::exp(-0.7), u = 0.3 + s * 0.4, act = std::tanh(u);
  const double expected =
      -0.5 * 0.16 - std::log(s) - 0.5 * std::log(2 * M_PI) - std::log(1 - act * act + 1e-6);
  EXPECT_NEAR(dist.action()(0, 0), act, 1e-14);
  EXPECT_NEAR(dist.log_prob()(0), expected, 1e-12);
  MatD mean(1, 1);
  SquashedGaussian<double>::mean_action(head, mean);
  EXPECT_NEAR(mean(0, 0), std::tanh(0.3), 1e-15);
  EXPECT_THROW(dist.sample(MatD(3, 1), noise), InvalidArgument);
  EXPECT_THROW(SquashedGaussian<double>(0, 1), InvalidArgument);
}

TEST(Adam, MatchesPyTorchFormula) {
  Adam<double> adam(2, {.lr = 0.1});
  std::vector<double> p{1.0, -2.0};
  double m[2] = {0, 0}, v[2] = {0, 0};
  double ref[2] = {1.0, -2.0};
  for (int t = 1; t <= 3; ++t) {
    const std::vector<double> g{0.5 * t, -1.5 + t};
    adam.step(p, g);
    for (int i = 0; i < 2; ++i) {
      m[i] = 0.9 * m[i] + 0.1 * g[i];
      v[i] = 0.999 * v[i] + 0.001 * g[i] * g[i];
      const double denom = std::sqrt(v[i]) / std::sqrt(1 - std::pow(0.999, t)) + 1e-8;
      ref[i] -= 0.1 / (1 - std::pow(0.9, t)) * m[i] / denom;
    }
  }
  EXPECT_NEAR(p[0], ref[0], 1e-14);
  EXPECT_NEAR(p[1], ref[1], 1e-14);
  EXPECT_EQ(adam.steps(), 3);
  std::vector<double> wrong(3);
  EXPECT_THROW(adam.step(wrong, wrong), InvalidArgument);
  EXPECT_THROW(Adam<float>(1, {.lr = 0.0}), InvalidArgument);
  EXPECT_THROW(Adam<float>(1, {.beta1 = 1.0}), InvalidArgument);
}

TEST(Polyak, AveragesTowardsSource) {
  std::vector<float> target{1.0f, 2.0f}, source{3.0f, -2.0f};
  polyak_update<float>(target, source, 0.25f);
  EXPECT_FLOAT_EQ(target[0], 1.5f);
  EXPECT_FLOAT_EQ(target[1], 1.0f);
  EXPECT_THROW(polyak_update<float>(target, std::vector<float>(3), 0.1f), InvalidArgument);
  EXPECT_THROW(polyak_update<float>(target, source, 1.5f), InvalidArgument);
}

TEST(AllocationGuard, CountsHeapAllocations) {
  testing::AllocationGuard guard;
  std::vector<int>* v = new std::vector<int>(100000);
  Eigen::MatrixXf big(300, 300);
  EXPECT_GE(guard.stats().count, 2u);
  EXPECT_GE(guard.stats().max_bytes, 360000u);
  delete v;
}

TEST(AllocationGuard, PassesAllocateNothing) {
  Rng rng(4);
  Mlp<float> net(23, {256, 256}, 12);
  net.init_default(rng);
  MlpBatch<float> batch(net, 256);
  SquashedGaussian<float> dist(6, 256);
  Adam<float> adam(net.num_params());
  std::vector<float> grad(net.num_params(), 0.0f);
  Eigen::MatrixXf noise = Eigen::MatrixXf::Random(6, 256);
  Eigen::MatrixXf d_action = Eigen::MatrixXf::Random(6, 256);
  Eigen::VectorXf d_logp = Eigen::VectorXf::Random(256);
  batch.input().setRandom();
  Mlp<float> target = net;
  testing::AllocationGuard guard;
  for (int i = 0; i < 3; ++i) {
    forward(net, batch);
    dist.sample(batch.output(), noise);
    dist.backward(&d_action, d_logp, batch.output_grad());
    backward(net, batch, grad.data(), 17, 23);
    adam.step(net.params(), grad);
    polyak_update<float>(target.params(), net.params(), 0.005f);
  }
  EXPECT_EQ(guard.stats().count, 0u);
}

}  // namespace
}  // namespace dsrl::nn
