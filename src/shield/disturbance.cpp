#include "dsrl/shield/disturbance.h"

#include <fmt/format.h>

#include <cmath>
#include <string>

#include "dsrl/core/error.h"
#include "shield_internal.h"

namespace dsrl::shield {

namespace {

// The plant plus w, uniform in [-bound, bound] per entry, after every step. Its generator is its
// own (a clone continues the same stream), so one episode's disturbance is one stream.
class DisturbedPlant final : public plant::Plant {
 public:
  DisturbedPlant(std::unique_ptr<plant::Plant> inner, double bound, std::uint64_t seed)
      : Plant(inner->state_dim(), inner->action_dim(), inner->dt()), inner_(std::move(inner)), bound_(bound),
        rng_(seed) {}
  DisturbedPlant(const DisturbedPlant& other)
      : Plant(other), inner_(other.inner_->clone()), bound_(other.bound_), rng_(other.rng_) {}
  std::string kind() const override { return inner_->kind(); }
  std::unique_ptr<plant::Plant> clone() const override { return std::make_unique<DisturbedPlant>(*this); }

 protected:
  void do_step(const Eigen::Ref<const Vector>& x, const Eigen::Ref<const Vector>& u,
               Eigen::Ref<Vector> x_next) const override {
    if (inner_->step(x, u, x_next) == plant::StepStatus::diverged) {
      x_next.setConstant(std::numeric_limits<double>::quiet_NaN());
      return;
    }
    for (Eigen::Index i = 0; i < x_next.size(); ++i) x_next[i] += rng_.uniform(-bound_, bound_);
  }

 private:
  std::unique_ptr<plant::Plant> inner_;
  double bound_;
  mutable Rng rng_;
};

Matrix perturbed(const Matrix& m, double bound, Rng& rng) {
  Matrix out = m;
  for (Eigen::Index j = 0; j < out.cols(); ++j)
    for (Eigen::Index i = 0; i < out.rows(); ++i) out(i, j) *= 1.0 + rng.uniform(-bound, bound);
  return out;
}

double parse_bound(const std::string& item, std::string_view text) {
  const std::optional<double> value = detail::finite_number(item);
  require(value && *value >= 0.0,
          "--disturbance '{}': expected W or W,P with numbers >= 0 (state bound, relative parameter bound)", text);
  return *value;
}

}  // namespace

Disturbance parse_disturbance(std::string_view text, std::uint64_t seed) {
  const std::string s(text);
  const std::size_t comma = s.find(',');
  Disturbance d;
  d.seed = seed;
  d.state = parse_bound(s.substr(0, comma), text);
  if (comma != std::string::npos) d.parameters = parse_bound(s.substr(comma + 1), text);
  return d;
}

task::Task disturbed_task(const task::Task& task, const Disturbance& disturbance, std::uint64_t stream) {
  require(std::isfinite(disturbance.state) && disturbance.state >= 0.0 && std::isfinite(disturbance.parameters) &&
              disturbance.parameters >= 0.0,
          "--disturbance: bounds must be >= 0 (got {}, {})", disturbance.state, disturbance.parameters);
  Rng rng(disturbance.seed);
  for (std::uint64_t i = 0; i < stream; ++i) rng.split();
  Rng episode = rng.split();
  task::TaskDefinition d = task.definition();
  std::unique_ptr<plant::Plant> inner = std::move(d.plant);
  if (const auto* linear = dynamic_cast<const plant::LinearPlant*>(&task.plant());
      linear && disturbance.parameters > 0.0) {
    inner = std::make_unique<plant::LinearPlant>(perturbed(linear->A(), disturbance.parameters, episode),
                                                 perturbed(linear->B(), disturbance.parameters, episode),
                                                 linear->dt(), linear->time());
  }
  d.plant = std::make_unique<DisturbedPlant>(std::move(inner), disturbance.state, episode());
  return task::Task(std::move(d));
}

}  // namespace dsrl::shield
