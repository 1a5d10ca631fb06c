#include "dsrl/agent/learner.h"

#include <fmt/format.h>

#include "dsrl/agent/dgpq.h"
#include "dsrl/agent/sac_learner.h"
#include "dsrl/core/error.h"

namespace dsrl::agent {

const char* to_string(ProgressUnit unit) { return unit == ProgressUnit::step ? "step" : "episode"; }

void Learner::learn(std::int64_t until, Callback* callback) {
  require(until >= progress(), "learn: asked to learn until {} {}s, but {} are done already",
          until, to_string(unit()), progress());
  begin_learning();
  if (callback != nullptr) callback->on_training_start(*this);
  while (progress() < until) {
    step();
    if (callback != nullptr && !callback->on_step(*this)) break;
  }
  if (callback != nullptr) callback->on_training_end(*this);
}

void write_policy(const Learner& learner, ArchiveWriter& out) {
  out.put_string(learner.algorithm());
  out.put<std::int32_t>(learner.environment().observation_dim());
  learner.save_policy(out);
}

namespace {

// Holds the parameters a policy reads by reference, so the policy stays valid after the model
// that made it is gone.
template <class Parameters>
class KeepAlivePolicy final : public env::Policy {
 public:
  KeepAlivePolicy(std::shared_ptr<const Parameters> parameters, std::unique_ptr<env::Policy> inner)
      : parameters_(std::move(parameters)), inner_(std::move(inner)) {}
  void act(const Eigen::Ref<const Matrix>& observations, Eigen::Ref<Matrix> actions) override {
    inner_->act(observations, actions);
  }

 private:
  std::shared_ptr<const Parameters> parameters_;
  std::unique_ptr<env::Policy> inner_;
};

}  // namespace

PolicyModel read_policy(ArchiveReader& in) {
  PolicyModel model;
  model.algorithm = in.get_string("algorithm", 64);
  model.observation_dim = in.get<std::int32_t>("observation size");
  if (model.observation_dim < 1 || model.observation_dim > (1 << 20))
    in.fail("observation size", fmt::format("is {}", model.observation_dim));
  if (model.algorithm == kSacName) {
    auto p = std::make_shared<const SacPolicyParameters>(read_sac_policy(in));
    if (p->actor.input_size() != model.observation_dim)
      in.fail("actor", fmt::format("takes {} inputs, the policy's observation has {}",
                                   p->actor.input_size(), model.observation_dim));
    model.sac = p;
    model.factory = [p]() -> std::unique_ptr<env::Policy> {
      return std::make_unique<KeepAlivePolicy<SacPolicyParameters>>(
          p, std::make_unique<SacActorPolicy>(p->actor, p->action_low, p->action_high,
                                              env::kMaxPolicyBatch));
    };
  } else if (model.algorithm == kDgpqName) {
    auto p = std::make_shared<const DgpqPolicyParameters>(read_dgpq_policy(in));
    if (p->envelopes.front().input_dim() != model.observation_dim)
      in.fail("envelope dimension", fmt::format("is {}, the policy's observation has {}",
                                                p->envelopes.front().input_dim(),
                                                model.observation_dim));
    model.dgpq = p;
    model.factory = [p]() -> std::unique_ptr<env::Policy> {
      return std::make_unique<KeepAlivePolicy<DgpqPolicyParameters>>(
          p, std::make_unique<DgpqGreedyPolicy>(p->envelopes, p->feature_weights, kDgpqTieSeed));
    };
  } else {
    in.fail("algorithm", fmt::format("is '{}', which this dsrl does not know", model.algorithm));
  }
  return model;
}

}  // namespace dsrl::agent
