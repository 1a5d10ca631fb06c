#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "dsrl/core/error.h"
#include "dsrl/verify/certification/bounds.h"
#include "network_bounds_internal.h"
#include "rounding_internal.h"

namespace dsrl::verify {

namespace {

using controller::Activation;

// Slack on the offsets of a relaxation, relative to the magnitudes involved: covers the few
// roundings in computing lambda * x and the function values (each at most a few units of 2^-53).
double offset_slack(double lo, double hi) { return 1e-15 * (1.0 + std::abs(lo) + std::abs(hi)) + kTiny; }

double activate(Activation a, double x) {
  switch (a) {
    case Activation::identity: return x;
    case Activation::relu: return std::max(x, 0.0);
    case Activation::tanh: return std::tanh(x);
    case Activation::sigmoid: return 1.0 / (1.0 + std::exp(-x));
  }
  DSRL_ASSERT(false);
  return 0.0;
}

// The smallest slope of tanh / sigmoid on [lo, hi] (both derivatives are even and decrease in |x|,
// so it is attained at an end), made slightly smaller so that rounding cannot make it too large.
double min_slope(Activation a, double lo, double hi) {
  const double x = std::max(std::abs(lo), std::abs(hi));
  double slope = 0.0;
  if (a == Activation::tanh) {
    const double c = std::cosh(x);
    slope = std::isfinite(c) ? 1.0 / (c * c) : 0.0;
  } else {
    const double c = std::cosh(x);
    slope = std::isfinite(c) ? 1.0 / (2.0 + 2.0 * c) : 0.0;
  }
  return slope * (1.0 - 1e-10);
}

// Row-wise relaxations y_i = lambda_i x_i + mid_i + half_i e_new(i), collected and then applied
// to the whole zonotope at once (scaling rows of a column-major matrix one by one is slow).
struct RowMaps {
  Vector lambda, mid, half;
  explicit RowMaps(Eigen::Index n)
      : lambda(Vector::Ones(n)), mid(Vector::Zero(n)), half(Vector::Zero(n)) {}
  // Row i such that f(x) - lambda x lies in [off_lo, off_hi] for the row's values x.
  void set(Eigen::Index i, double l, double off_lo, double off_hi) {
    lambda[i] = l;
    mid[i] = 0.5 * (off_lo + off_hi);
    half[i] = up(0.5 * (off_hi - off_lo)) + std::abs(mid[i]) * kDoubleUnit;
  }
  void constant(Eigen::Index i, double value) {
    lambda[i] = 0.0;
    mid[i] = value;
    half[i] = 0.0;
  }
};

void apply(Zonotope& z, const RowMaps& maps) {
  const Vector magnitude = z.center.cwiseAbs() + z.generators.cwiseAbs().rowwise().sum() + z.box;
  z.center = maps.lambda.cwiseProduct(z.center) + maps.mid;
  z.generators = maps.lambda.asDiagonal() * z.generators;
  const double g = rounding_gamma(static_cast<int>(z.generators.cols()) + 4);
  z.box = maps.lambda.cwiseAbs().cwiseProduct(z.box + 2.0 * kDoubleUnit * magnitude) +
          g * maps.lambda.cwiseAbs().cwiseProduct(z.box);
  z.box.array() += kTiny;
  Eigen::Index fresh = 0;
  for (Eigen::Index i = 0; i < maps.half.size(); ++i) fresh += maps.half[i] > 0.0;
  if (fresh == 0) return;
  const Eigen::Index p = z.generators.cols();
  z.generators.conservativeResize(Eigen::NoChange, p + fresh);
  z.generators.rightCols(fresh).setZero();
  for (Eigen::Index i = 0, c = p; i < maps.half.size(); ++i)
    if (maps.half[i] > 0.0) z.generators(i, c++) = maps.half[i];
}

// max(x, a) for row i with x in [lo, hi].
void relax_max_constant(RowMaps& maps, Eigen::Index i, double lo, double hi, double a) {
  if (lo >= a) return;
  if (hi <= a) {
    maps.constant(i, a);
    return;
  }
  // max(x, a) - lambda x = a + relu(x - a) - lambda x lies in (1 - lambda) a + [0, beta].
  const double lambda = (hi - a) / (hi - lo);
  const double beta = std::max(-lambda * (lo - a), (1.0 - lambda) * (hi - a));
  const double base = (1.0 - lambda) * a;
  const double slack = offset_slack(lo, hi) + std::abs(a) * 1e-15;
  maps.set(i, lambda, base - slack, base + beta + slack);
}

// min(x, b) for row i with x in [lo, hi].
void relax_min_constant(RowMaps& maps, Eigen::Index i, double lo, double hi, double b) {
  if (hi <= b) return;
  if (lo >= b) {
    maps.constant(i, b);
    return;
  }
  // min(x, b) - lambda x = b - relu(b - x) - lambda x + ... lies in (1 - lambda) b - [0, beta].
  const double lambda = (b - lo) / (hi - lo);
  const double beta = std::max(lambda * (hi - b), (1.0 - lambda) * (b - lo));
  const double base = (1.0 - lambda) * b;
  const double slack = offset_slack(lo, hi) + std::abs(b) * 1e-15;
  maps.set(i, lambda, base - beta - slack, base + slack);
}

// Moves every column past `shared` into the interval part.
void fold_columns(Zonotope& z, int shared) {
  const Eigen::Index extra = z.generators.cols() - shared;
  if (extra <= 0) return;
  const Vector folded = z.generators.rightCols(extra).cwiseAbs().rowwise().sum();
  z.box = ((z.box + folded) * (1.0 + rounding_gamma(static_cast<int>(extra) + 3))).array() + kTiny;
  z.generators.conservativeResize(Eigen::NoChange, shared);
}

// Interval bounds of a layer's pre-activation from interval inputs: W c + b +- |W| r.
void interval_affine(const Matrix& W, const Vector& b, const Vector& lo, const Vector& hi,
                     Vector& out_lo, Vector& out_hi) {
  const Vector c = 0.5 * (lo + hi);
  Vector r = 0.5 * (hi - lo);
  for (Eigen::Index i = 0; i < r.size(); ++i) r[i] = up(r[i]) + std::abs(c[i]) * kDoubleUnit;
  const Matrix absW = W.cwiseAbs();
  const Vector center = W * c + b;
  const Vector error =
      rounding_gamma(static_cast<int>(W.cols()) + 2) * (absW * c.cwiseAbs() + b.cwiseAbs());
  const Vector radius = absW * r + error;
  out_lo.resize(center.size());
  out_hi.resize(center.size());
  for (Eigen::Index i = 0; i < center.size(); ++i) {
    const double rad = inflate(radius[i], static_cast<int>(W.cols()) + 2);
    out_lo[i] = down(center[i] - rad);
    out_hi[i] = up(center[i] + rad);
  }
}

}  // namespace

void relax_activation(Activation activation, Zonotope& z, Vector& lo, Vector& hi) {
  if (activation == Activation::identity) return;
  RowMaps maps(z.center.size());
  for (Eigen::Index i = 0; i < z.center.size(); ++i) {
    const double l = lo[i], h = hi[i];
    if (activation == Activation::relu) {
      relax_max_constant(maps, i, l, h, 0.0);
      lo[i] = std::max(l, 0.0);
      hi[i] = std::max(h, 0.0);
      continue;
    }
    const double fl = activate(activation, l), fh = activate(activation, h);
    const double error = 4.0 * kDoubleUnit + kTiny;  // std::tanh / exp: a few ulp of |f| <= 1
    const double slack = offset_slack(l, h);
    // f(x) - lambda x is non-decreasing on [l, h] for lambda <= the smallest slope there.
    const double lambda = h - l > 1e-12 * (1.0 + std::abs(l)) ? min_slope(activation, l, h) : 0.0;
    maps.set(i, lambda, fl - error - lambda * l - slack, fh + error - lambda * h + slack);
    lo[i] = down(fl - error);
    hi[i] = up(fh + error);
  }
  apply(z, maps);
}

namespace {

// Linear bounds of an activation on [lo, hi]: lower_slope x + lower_offset <= f(x) <=
// upper_slope x + upper_offset, with the float evaluation's error in the offsets.
struct Relaxation {
  Vector lower_slope, lower_offset, upper_slope, upper_offset;
};

Relaxation relaxation(Activation activation, const Vector& lo, const Vector& hi) {
  const Eigen::Index n = lo.size();
  Relaxation r{Vector::Zero(n), Vector::Zero(n), Vector::Zero(n), Vector::Zero(n)};
  for (Eigen::Index i = 0; i < n; ++i) {
    const double l = lo[i], h = hi[i];
    switch (activation) {
      case Activation::identity:
        r.lower_slope[i] = r.upper_slope[i] = 1.0;
        break;
      case Activation::relu:
        if (l >= 0.0) {
          r.lower_slope[i] = r.upper_slope[i] = 1.0;
        } else if (h > 0.0) {
          // Upper: the chord through (l, 0) and (h, h); lower: 0 or x, whichever is closer
          // (CROWN's adaptive choice).
          const double lambda = h / (h - l);
          r.upper_slope[i] = lambda;
          r.upper_offset[i] = -lambda * l + offset_slack(l, h);
          r.lower_slope[i] = h > -l ? 1.0 : 0.0;
        }
        break;
      case Activation::tanh:
      case Activation::sigmoid: {
        const double error = kFloatActivationError + 4.0 * kDoubleUnit + offset_slack(l, h);
        const double fl = activate(activation, l), fh = activate(activation, h);
        if (!(h - l > 1e-12 * (1.0 + std::abs(l)))) {
          r.lower_offset[i] = fl - error;
          r.upper_offset[i] = fh + error;
          break;
        }
        // Both are convex below 0 and concave above: a chord bounds from the concave side's
        // below (convex side's above), a tangent at the midpoint from the other side; across 0,
        // parallel lines of the smallest slope (f - lambda x is non-decreasing).
        const double m = 0.5 * (l + h);
        const double fm = activate(activation, m);
        const double slope_m = activation == Activation::tanh ? 1.0 / (std::cosh(m) * std::cosh(m))
                                                              : 1.0 / (2.0 + 2.0 * std::cosh(m));
        const double chord = (fh - fl) / (h - l);
        if (l >= 0.0) {
          r.lower_slope[i] = chord;
          r.lower_offset[i] = fl - chord * l - error;
          r.upper_slope[i] = slope_m;
          r.upper_offset[i] = fm - slope_m * m + error;
        } else if (h <= 0.0) {
          r.upper_slope[i] = chord;
          r.upper_offset[i] = fl - chord * l + error;
          r.lower_slope[i] = slope_m;
          r.lower_offset[i] = fm - slope_m * m - error;
        } else {
          const double lambda = min_slope(activation, l, h);
          r.lower_slope[i] = r.upper_slope[i] = lambda;
          r.lower_offset[i] = fl - lambda * l - error;
          r.upper_offset[i] = fh - lambda * h + error;
        }
        break;
      }
    }
  }
  return r;
}

// Back-substitution (CROWN, Zhang et al. 2018; DeepPoly, Singh et al. 2019): linear lower
// bounds, over the input's noise symbols v, of rows of Lambda times a layer's pre-activation.
class BackSubstitution {
 public:
  /// The input is c0 + G v; margins[k] bounds layer k's float error, relax[k] relaxes its
  /// activation (filled in by the caller layer by layer, before they are needed).
  BackSubstitution(const controller::Network& network, const Vector& c0, const Matrix& G,
                   const std::vector<Vector>& margins, const std::vector<Relaxation>& relax)
      : network_(network), c0_(c0), G_(G), Gabs_(G.cwiseAbs()), margins_(margins), relax_(relax) {}

  // Lower bound of Lambda z_top (Lambda: r x width(top)) as coef v + d for all v in [-1,1]^q.
  void lower(const Matrix& lambda, int top, Matrix& coef, Vector& d) const {
    Matrix C = lambda, Cabs = lambda.cwiseAbs();
    d = Vector::Zero(lambda.rows());
    Vector dabs = Vector::Zero(lambda.rows());
    int terms = 4;
    for (int k = top;; --k) {
      const controller::Layer& layer = network_.layer(k);
      d += C * layer.bias - C.cwiseAbs() * margins_[static_cast<std::size_t>(k)];
      dabs += Cabs * layer.bias.cwiseAbs() + C.cwiseAbs() * margins_[static_cast<std::size_t>(k)];
      const Matrix D = C * layer.weight;
      const Matrix Dabs = Cabs * layer.weight.cwiseAbs();
      terms += layer.input_size() + 2;
      if (k == 0) {
        d += D * c0_;
        dabs += Dabs * c0_.cwiseAbs();
        coef = D * G_;
        dabs += (Dabs * Gabs_).rowwise().sum();
        break;
      }
      const Relaxation& r = relax_[static_cast<std::size_t>(k - 1)];
      const auto positive = D.array() >= 0.0;
      const Eigen::ArrayXXd lo_slope = D.array().rowwise() * r.lower_slope.transpose().array();
      const Eigen::ArrayXXd up_slope = D.array().rowwise() * r.upper_slope.transpose().array();
      const Eigen::ArrayXXd lo_off = D.array().rowwise() * r.lower_offset.transpose().array();
      const Eigen::ArrayXXd up_off = D.array().rowwise() * r.upper_offset.transpose().array();
      C = positive.select(lo_slope, up_slope).matrix();
      d += positive.select(lo_off, up_off).rowwise().sum().matrix();
      const Vector slope_abs = r.lower_slope.cwiseAbs().cwiseMax(r.upper_slope.cwiseAbs());
      const Vector offset_abs = r.lower_offset.cwiseAbs().cwiseMax(r.upper_offset.cwiseAbs());
      Cabs = (Dabs.array().rowwise() * slope_abs.transpose().array()).matrix();
      dabs += Dabs * offset_abs;
    }
    terms += static_cast<int>(G_.cols());
    // Rounding: the computed bound is within gamma_terms of the same computation on magnitudes.
    const double g = rounding_gamma(terms);
    for (Eigen::Index i = 0; i < d.size(); ++i) d[i] = down(d[i] - inflate(g * dabs[i], terms));
  }

  // Lower bound of Lambda a_top, a_top = activation(z_top) the layer's output.
  void lower_post(const Matrix& lambda, int top, Matrix& coef, Vector& d) const {
    const Relaxation& r = relax_[static_cast<std::size_t>(top)];
    const auto positive = lambda.array() >= 0.0;
    const Matrix C = positive.select(lambda.array().rowwise() * r.lower_slope.transpose().array(),
                                     lambda.array().rowwise() * r.upper_slope.transpose().array())
                         .matrix();
    const Vector d0 = positive.select(lambda.array().rowwise() * r.lower_offset.transpose().array(),
                                      lambda.array().rowwise() * r.upper_offset.transpose().array())
                          .rowwise()
                          .sum()
                          .matrix();
    lower(C, top, coef, d);
    const Vector offset_abs = r.lower_offset.cwiseAbs().cwiseMax(r.upper_offset.cwiseAbs());
    const Vector e = rounding_gamma(static_cast<int>(lambda.cols()) + 2) * (lambda.cwiseAbs() * offset_abs);
    d += d0;
    for (Eigen::Index i = 0; i < d.size(); ++i) d[i] = down(d[i] - inflate(e[i], 4));
  }

  // Interval bounds of z_top: the lower bound of z and of -z, concretised over the box.
  void bounds(int top, Vector& lo, Vector& hi) const {
    const int n = network_.layer(top).output_size();
    Matrix coef;
    Vector d;
    lower(Matrix::Identity(n, n), top, coef, d);
    lo = d - inflated_abs_sum(coef);
    lower(-Matrix::Identity(n, n), top, coef, d);
    hi = -(d - inflated_abs_sum(coef));
    for (Eigen::Index i = 0; i < lo.size(); ++i) {
      lo[i] = down(lo[i]);
      hi[i] = up(hi[i]);
    }
  }

  static Vector inflated_abs_sum(const Matrix& coef) {
    Vector s = coef.cwiseAbs().rowwise().sum();
    for (Eigen::Index i = 0; i < s.size(); ++i) s[i] = inflate(s[i], static_cast<int>(coef.cols()) + 1);
    return s;
  }

 private:
  const controller::Network& network_;
  const Vector& c0_;
  const Matrix& G_;
  Matrix Gabs_;
  const std::vector<Vector>& margins_;
  const std::vector<Relaxation>& relax_;
};

}  // namespace

namespace {

void require_affine_inputs(const controller::Network& network) {
  require(!network.has_angle_inputs(),
          "network bounds: the network takes the cos and sin of angle inputs, which these bounds "
          "(affine layers and their activations) do not cover");
}

}  // namespace

Zonotope network_image(const controller::Network& network, const Zonotope& input, int shared,
                       const NetworkPrecision& precision, const NetworkImageOptions& options) {
  require(input.dim() == network.input_size(),
          "network bounds: {} inputs for a network of {}", input.dim(), network.input_size());
  require_affine_inputs(network);
  DSRL_ASSERT(shared >= 0 && shared <= input.columns());
  const bool zonotope = options.method != BoundMethod::interval;
  const bool linear = options.method == BoundMethod::linear;
  Zonotope z = input;
  Vector ilo, ihi;
  hull(input, ilo, ihi);
  if (!zonotope) {
    // Intervals only: start from the hull, with no symbol kept.
    z = Zonotope::point(0.5 * (ilo + ihi), shared);
    for (Eigen::Index i = 0; i < ilo.size(); ++i)
      z.box[i] = up(0.5 * (ihi[i] - ilo[i])) + std::abs(z.center[i]) * kDoubleUnit;
  }
  // The back-substitution's input symbols: the input's columns, then its interval part.
  Matrix G;
  if (linear) {
    G = Matrix::Zero(input.dim(), input.columns() + input.dim());
    G.leftCols(input.columns()) = input.generators;
    G.rightCols(input.dim()).diagonal() = input.box;
  }
  std::vector<Vector> margins;
  std::vector<Relaxation> relaxations;
  const BackSubstitution back(network, input.center, G, margins, relaxations);
  Vector shift = precision.input_shift;
  if (shift.size() != network.input_size()) shift = Vector::Zero(network.input_size());

  const int layers = network.num_layers();
  for (int l = 0; l < layers; ++l) {
    const controller::Layer& layer = network.layer(l);
    // The float evaluation's error on this layer: gamma_{k+3} (|W| A + |b|), A bounding |input|
    // (on the first layer |x| + 2 |shift|: the observation is the shifted state, see subject.h).
    Vector magnitude = ilo.cwiseAbs().cwiseMax(ihi.cwiseAbs());
    if (l == 0) magnitude += 2.0 * shift.cwiseAbs();
    Vector margin = rounding_gamma(layer.input_size() + 3, kFloatUnit) *
                    (layer.weight.cwiseAbs() * magnitude + layer.bias.cwiseAbs());
    for (Eigen::Index i = 0; i < margin.size(); ++i)
      margin[i] = inflate(margin[i], layer.input_size() + 3);
    margins.push_back(margin);

    // The pre-activation's bounds: intervals, the zonotope's hull, back-substitution; all sound,
    // so their intersection is.
    Vector lo, hi;
    interval_affine(layer.weight, layer.bias, ilo, ihi, lo, hi);
    lo -= margin;
    hi += margin;
    if (zonotope) {
      z = affine_map(layer.weight, z, layer.bias);
      z.box += margin;
      Vector zlo, zhi;
      hull(z, zlo, zhi);
      lo = lo.cwiseMax(zlo);
      hi = hi.cwiseMin(zhi);
    } else {
      z = Zonotope::point(0.5 * (lo + hi), shared);
      for (Eigen::Index i = 0; i < lo.size(); ++i)
        z.box[i] = up(0.5 * (hi[i] - lo[i])) + std::abs(z.center[i]) * kDoubleUnit;
    }
    if (linear && l > 0) {
      Vector blo, bhi;
      back.bounds(l, blo, bhi);
      lo = lo.cwiseMax(blo);
      hi = hi.cwiseMin(bhi);
    }
    hi = hi.cwiseMax(lo);  // bounds of different methods meet at worst in a point
    if (linear) relaxations.push_back(relaxation(layer.activation, lo, hi));
    relax_activation(layer.activation, z, lo, hi);
    if (layer.activation == Activation::tanh || layer.activation == Activation::sigmoid) {
      z.box.array() += kFloatActivationError;
      lo.array() -= kFloatActivationError;
      hi.array() += kFloatActivationError;
    }
    ilo = lo;
    ihi = hi;
  }
  fold_columns(z, shared);
  if (linear) {
    // The outputs' own linear bounds, lower <= y <= upper over the input symbols, as a set:
    // their mean plus half their gap. Row by row, the tighter of it and the zonotope is kept.
    const int n = network.output_size(), last = layers - 1;
    Matrix lc, uc;
    Vector ld, ud;
    back.lower_post(Matrix::Identity(n, n), last, lc, ld);
    back.lower_post(-Matrix::Identity(n, n), last, uc, ud);
    uc = -uc;
    ud = -ud;
    const int q = static_cast<int>(lc.cols());
    for (int i = 0; i < n; ++i) {
      const double gap = 0.5 * (ud[i] - ld[i]) + 0.5 * (uc.row(i) - lc.row(i)).cwiseAbs().sum();
      const Eigen::RowVectorXd mean = 0.5 * (lc.row(i) + uc.row(i));
      double box = inflate(gap + mean.tail(q - shared).cwiseAbs().sum(), q + 4);
      const double center = 0.5 * (ld[i] + ud[i]);
      box += 2.0 * kDoubleUnit * (std::abs(center) + mean.cwiseAbs().sum()) + kTiny;
      if (box + mean.head(shared).cwiseAbs().sum() <
          z.box[i] + z.generators.row(i).cwiseAbs().sum()) {
        z.center[i] = center;
        z.generators.row(i) = mean.head(shared);
        z.box[i] = box;
      }
    }
  }

  // The output map s y + o, and its float rounding: low + (y + 1)/2 span (SAC's form) or s y + o
  // (the network's), both within gamma_5 (|o| + |s| (3 + 2 |y|)).
  const Vector& s = network.output_scale();
  const Vector& o = network.output_offset();
  const Vector ymag = ilo.cwiseAbs().cwiseMax(ihi.cwiseAbs());
  const Vector out_margin =
      rounding_gamma(5, kFloatUnit) *
      (o.cwiseAbs().array() + s.cwiseAbs().array() * (3.0 + 2.0 * ymag.array())).matrix();
  z = affine_map(Matrix(s.asDiagonal()), z, o);
  Vector olo(s.size()), ohi(s.size());
  for (Eigen::Index i = 0; i < s.size(); ++i) {
    const double a = s[i] * ilo[i] + o[i], b = s[i] * ihi[i] + o[i];
    const double err = inflate(out_margin[i], 6) + 4.0 * kDoubleUnit * (std::abs(a) + std::abs(b));
    z.box[i] += err;
    olo[i] = down(std::min(a, b) - err);
    ohi[i] = up(std::max(a, b) + err);
  }

  if (options.interval_low != nullptr) *options.interval_low = olo;
  if (options.interval_high != nullptr) *options.interval_high = ohi;
  if (options.clip != nullptr) {
    const Box& box = *options.clip;
    DSRL_ASSERT(box.dim() == z.dim());
    Vector zlo, zhi;
    hull(z, zlo, zhi);
    Vector lo = zlo.cwiseMax(olo), hi = zhi.cwiseMin(ohi);
    if ((lo.array() < box.low().array()).any() || (hi.array() > box.high().array()).any()) {
      RowMaps low(lo.size());
      for (Eigen::Index i = 0; i < lo.size(); ++i) relax_max_constant(low, i, lo[i], hi[i], box.low()[i]);
      apply(z, low);
      hull(z, zlo, zhi);
      lo = zlo.cwiseMax(lo.cwiseMax(box.low()));
      hi = zhi.cwiseMin(hi.cwiseMax(box.low()));
      RowMaps high(lo.size());
      for (Eigen::Index i = 0; i < lo.size(); ++i) relax_min_constant(high, i, lo[i], hi[i], box.high()[i]);
      apply(z, high);
      fold_columns(z, shared);
    }
  }
  return z;
}

std::string to_string(BoundMethod method) {
  switch (method) {
    case BoundMethod::interval: return "interval";
    case BoundMethod::zonotope: return "zonotope";
    case BoundMethod::linear: return "linear";
  }
  DSRL_ASSERT(false);
  return "";
}

BoundMethod parse_bound_method(std::string_view name) {
  for (BoundMethod m : {BoundMethod::interval, BoundMethod::zonotope, BoundMethod::linear})
    if (to_string(m) == name) return m;
  throw InvalidArgument(
      fmt::format("unknown bound method '{}' (expected one of: interval, zonotope, linear)", name));
}

OutputBounds network_output_bounds(const controller::Network& network, const Box& inputs,
                                   BoundMethod method, const NetworkPrecision& precision) {
  require(inputs.dim() == network.input_size(),
          "network bounds: the input box has {} dimensions, the network takes {} inputs",
          inputs.dim(), network.input_size());
  require_affine_inputs(network);
  const Zonotope input = Zonotope::from_box(inputs.low(), inputs.high());
  NetworkImageOptions options;
  options.method = method;
  Vector ilo, ihi;
  options.interval_low = &ilo;
  options.interval_high = &ihi;
  const Zonotope out = network_image(network, input, input.columns(), precision, options);
  OutputBounds bounds;
  hull(out, bounds.low, bounds.high);
  bounds.low = bounds.low.cwiseMax(ilo);
  bounds.high = bounds.high.cwiseMin(ihi);
  return bounds;
}

}  // namespace dsrl::verify
