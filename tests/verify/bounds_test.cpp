// Soundness of the building blocks: network bounds against float evaluation, zonotope maps,
// set relations and the linearised distance against sampled points; the float activation margin
// against Eigen's float tanh on a dense grid.

#include "dsrl/verify/certification/bounds.h"

#include <gtest/gtest.h>

#include <cmath>

#include "dsrl/core/random.h"
#include "verify/network_bounds_internal.h"
#include "verify/region_internal.h"
#include "verify/rounding_internal.h"
#include "verify/zonotope_internal.h"

namespace dsrl::verify {
namespace {

using controller::Activation;

controller::Network random_network(Rng& rng, int in, std::vector<int> hidden, int out,
                                   Activation activation, bool output_map) {
  std::vector<controller::Layer> layers;
  int from = in;
  hidden.push_back(out);
  for (std::size_t l = 0; l < hidden.size(); ++l) {
    Matrix w(hidden[l], from);
    Vector b(hidden[l]);
    for (Eigen::Index i = 0; i < w.size(); ++i) w.data()[i] = static_cast<float>(rng.normal() / std::sqrt(from));
    for (Eigen::Index i = 0; i < b.size(); ++i) b[i] = static_cast<float>(0.3 * rng.normal());
    const bool last = l + 1 == hidden.size();
    layers.push_back({w, b, last ? Activation::tanh : activation});
    from = hidden[l];
  }
  if (!output_map) return controller::Network(layers);
  return controller::Network(layers, Vector::Constant(out, 2.5), Vector::Constant(out, -0.5));
}

Vector sample(const Box& box, Rng& rng) {
  Vector x(box.dim());
  box.sample(rng, x);
  return x;
}

TEST(NetworkBounds, ContainEveryFloatEvaluationInTheBox) {
  Rng rng(3);
  for (Activation act : {Activation::relu, Activation::tanh, Activation::sigmoid}) {
    for (int trial = 0; trial < 6; ++trial) {
      const controller::Network net = random_network(rng, 4, {16, 16}, 2, act, trial % 2 == 0);
      Vector lo(4), hi(4);
      for (int i = 0; i < 4; ++i) {
        lo[i] = rng.uniform(-3.0, 1.0);
        hi[i] = lo[i] + rng.uniform(0.0, trial < 3 ? 0.2 : 2.0);
      }
      const Box box(lo, hi);
      for (BoundMethod method : {BoundMethod::interval, BoundMethod::zonotope, BoundMethod::linear}) {
        const OutputBounds b = network_output_bounds(net, box, method);
        controller::Evaluator<float> f(net);
        Eigen::VectorXf y(2);
        for (int k = 0; k < 2000; ++k) {
          // The 16 corners first, then uniform points.
          Vector x = sample(box, rng);
          if (k < 16)
            for (int i = 0; i < 4; ++i) x[i] = ((k >> i) & 1) ? hi[i] : lo[i];
          f(x.cast<float>(), y);
          for (int i = 0; i < 2; ++i) {
            EXPECT_GE(double(y[i]), b.low[i]) << to_string(act) << " trial " << trial;
            EXPECT_LE(double(y[i]), b.high[i]) << to_string(act) << " trial " << trial;
          }
        }
      }
    }
  }
}

TEST(NetworkBounds, SymbolicIsExactOnAffineNetworksWhereIntervalsAreNot) {
  // y = W2 W1 x with W2 W1 = 0: the output is the constant b, intervals see |W2||W1| r.
  const Matrix w1 = (Matrix(2, 2) << 1, 1, 1, 1).finished();
  const Matrix w2 = (Matrix(1, 2) << 1, -1).finished();
  const controller::Network net({{w1, Vector::Zero(2), Activation::identity},
                                 {w2, make_vector({0.25}), Activation::identity}});
  const Box box(make_vector({-1, -1}), make_vector({1, 1}));
  const OutputBounds ibp = network_output_bounds(net, box, BoundMethod::interval);
  for (BoundMethod method : {BoundMethod::zonotope, BoundMethod::linear}) {
    const OutputBounds sym = network_output_bounds(net, box, method);
    EXPECT_NEAR(sym.low[0], 0.25, 1e-5);
    EXPECT_NEAR(sym.high[0], 0.25, 1e-5);
  }
  EXPECT_LE(ibp.low[0], -3.7);
  EXPECT_GE(ibp.high[0], 4.2);
}

TEST(NetworkBounds, BackSubstitutionIsTighterOnReluNetworks) {
  // On random two-layer ReLU networks over boxes where many units are unstable, CROWN-style
  // linear bounds are on average narrower than DeepZ's, and DeepZ's than intervals.
  Rng rng(7);
  double widths[3] = {0, 0, 0};
  for (int trial = 0; trial < 20; ++trial) {
    const controller::Network net = random_network(rng, 3, {32, 32}, 1, Activation::relu, false);
    const Box box(Vector::Constant(3, -0.5), Vector::Constant(3, 0.5));
    int k = 0;
    for (BoundMethod method : {BoundMethod::interval, BoundMethod::zonotope, BoundMethod::linear}) {
      const OutputBounds b = network_output_bounds(net, box, method);
      widths[k++] += b.high[0] - b.low[0];
    }
  }
  EXPECT_LT(widths[2], widths[1]);
  EXPECT_LT(widths[1], widths[0]);
}

TEST(NetworkBounds, OneReluNeuron) {
  const controller::Network net({{Matrix::Ones(1, 1), Vector::Zero(1), Activation::relu}});
  const OutputBounds b = network_output_bounds(net, Box(make_vector({-1}), make_vector({2})));
  EXPECT_NEAR(b.low[0], 0.0, 1e-5);
  EXPECT_NEAR(b.high[0], 2.0, 1e-5);
  EXPECT_LE(b.low[0], 0.0);
  EXPECT_GE(b.high[0], 2.0);
}

TEST(FloatActivations, StayWithinTheStatedMargin) {
  // What the policies compute: Eigen's float tanh (nn::Mlp, SquashedGaussian) and the network
  // evaluator's float tanh and sigmoid, against double on a dense grid of float inputs.
  constexpr int kPoints = 1 << 20;
  Eigen::ArrayXf x(kPoints);
  for (int i = 0; i < kPoints; ++i) x[i] = -12.0f + 24.0f * static_cast<float>(i) / (kPoints - 1);
  const Eigen::ArrayXf t = x.tanh();
  const Eigen::ArrayXf s = 1.0f / (1.0f + (-x).exp());
  double worst_tanh = 0.0, worst_sigmoid = 0.0;
  for (int i = 0; i < kPoints; ++i) {
    const double xd = x[i];
    worst_tanh = std::max(worst_tanh, std::abs(double(t[i]) - std::tanh(xd)));
    worst_sigmoid = std::max(worst_sigmoid, std::abs(double(s[i]) - 1.0 / (1.0 + std::exp(-xd))));
  }
  EXPECT_LT(worst_tanh, kFloatActivationError / 4) << worst_tanh;
  EXPECT_LT(worst_sigmoid, kFloatActivationError / 4) << worst_sigmoid;
}

Vector point_of(const Zonotope& z, Rng& rng, bool corner) {
  Vector e(z.columns()), h(z.dim());
  for (int j = 0; j < z.columns(); ++j) e[j] = corner ? (rng.uniform() < 0.5 ? -1.0 : 1.0) : rng.uniform(-1, 1);
  for (int i = 0; i < z.dim(); ++i) h[i] = corner ? (rng.uniform() < 0.5 ? -1.0 : 1.0) : rng.uniform(-1, 1);
  return z.center + z.generators * e + z.box.cwiseProduct(h);
}

Zonotope random_zonotope(Rng& rng, int n, int p, double scale) {
  Zonotope z = Zonotope::point(Vector::Zero(n), p);
  for (int i = 0; i < n; ++i) z.center[i] = rng.uniform(-2, 2);
  for (Eigen::Index i = 0; i < z.generators.size(); ++i) z.generators.data()[i] = scale * rng.normal();
  for (int i = 0; i < n; ++i) z.box[i] = 0.1 * scale * rng.uniform();
  return z;
}

TEST(Zonotope, MapsAndReductionsContainTheImages) {
  Rng rng(9);
  for (int trial = 0; trial < 20; ++trial) {
    const Zonotope z = random_zonotope(rng, 3, 6, 0.5);
    Matrix M(2, 3);
    for (Eigen::Index i = 0; i < M.size(); ++i) M.data()[i] = rng.normal();
    const Vector v = make_vector({0.3, -1.0});
    const Zonotope image = affine_map(M, z, v);
    Zonotope reduced = z;
    reduce_columns(reduced, 2);
    EXPECT_EQ(reduced.columns(), 2);
    Zonotope promoted = z;
    promote_box(promoted);
    EXPECT_EQ(promoted.box.cwiseAbs().sum(), 0.0);
    Vector ilo, ihi, rlo, rhi, plo, phi;
    hull(image, ilo, ihi);
    hull(reduced, rlo, rhi);
    hull(promoted, plo, phi);
    for (int k = 0; k < 300; ++k) {
      const Vector x = point_of(z, rng, k % 2 == 0);
      const Vector y = M * x + v;
      EXPECT_TRUE(((y.array() >= ilo.array()) && (y.array() <= ihi.array())).all());
      EXPECT_TRUE(((x.array() >= rlo.array()) && (x.array() <= rhi.array())).all());
      EXPECT_TRUE(((x.array() >= plo.array()) && (x.array() <= phi.array())).all());
    }
  }
}

TEST(Regions, RelationsHoldForEverySampledPoint) {
  Rng rng(11);
  const std::vector<Region> regions = {
      Region(Ball(make_vector({0, 0, 0}), 1.5)), Region(Box(make_vector({-1, -2, -1}), make_vector({1, 0.5, 2}))),
      // A disc over (x3, x1), any x2, and a polytope: relations on them must hold as well.
      Region(CoordinateBall({2, 0}, make_vector({0.2, -0.1}), 1.2, 3)),
      Region(Polytope((Matrix(3, 3) << 1, 1, 0, -1, 0, 0.5, 0, -1, -1).finished(), make_vector({1, 1, 1.5})))};
  int inside = 0, disjoint = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const Zonotope z = random_zonotope(rng, 3, 4, trial % 3 == 0 ? 0.05 : 0.4);
    for (const Region& region : regions) {
      const Relation r = relate(region, z);
      inside += r == Relation::inside;
      disjoint += r == Relation::disjoint;
      for (int k = 0; k < 60; ++k) {
        const Vector x = point_of(z, rng, k % 2 == 0);
        if (r == Relation::inside) {
          EXPECT_TRUE(region.contains(x));
        } else if (r == Relation::disjoint) {
          EXPECT_FALSE(region.contains(x));
        }
      }
    }
  }
  EXPECT_GT(inside, 40);
  EXPECT_GT(disjoint, 40);
}

TEST(Regions, LinearisedDistanceBoundsTheNorm) {
  Rng rng(13);
  const Vector c = make_vector({0.5, -0.2});
  for (int trial = 0; trial < 200; ++trial) {
    const Zonotope z = random_zonotope(rng, 2, 3, trial % 2 == 0 ? 0.05 : 1.0);
    const AffineScalar d = linearized_distance(z, c);
    for (int k = 0; k < 100; ++k) {
      Vector e(3), h(2);
      for (int j = 0; j < 3; ++j) e[j] = rng.uniform(-1, 1);
      for (int i = 0; i < 2; ++i) h[i] = rng.uniform(-1, 1);
      const Vector x = z.center + z.generators * e + z.box.cwiseProduct(h);
      // hypot, not (x - c).norm(): GCC 12 warns falsely (-Warray-bounds) on Eigen's packet load.
      const double value = std::hypot(x[0] - c[0], x[1] - c[1]);
      const double base = d.center + d.coef.dot(e);
      EXPECT_GE(value, base + d.lo - 1e-12);
      EXPECT_LE(value, base + d.hi + 1e-12);
    }
  }
}

TEST(Regions, HullOfScalarsContainsEachOption) {
  Rng rng(21);
  std::vector<AffineScalar> options;
  for (int k = 0; k < 3; ++k)
    options.push_back({rng.normal(), make_vector({rng.normal(), rng.normal()}), -0.1, 0.2});
  const AffineScalar h = hull_of(options);
  for (int trial = 0; trial < 500; ++trial) {
    const Vector e = make_vector({rng.uniform(-1, 1), rng.uniform(-1, 1)});
    for (const AffineScalar& o : options) {
      for (double extra : {o.lo, o.hi}) {
        const double value = o.center + o.coef.dot(e) + extra;
        EXPECT_GE(value, h.center + h.coef.dot(e) + h.lo - 1e-12);
        EXPECT_LE(value, h.center + h.coef.dot(e) + h.hi + 1e-12);
      }
    }
  }
}

}  // namespace
}  // namespace dsrl::verify
