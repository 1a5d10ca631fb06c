// The agent descriptors: the one place that knows each learner's name, actions, fields, budget
// unit and defaults.

#include "dsrl/run/agents.h"

#include <gtest/gtest.h>

#include "dsrl/core/error.h"
#include "dsrl/task/registry.h"

namespace dsrl::run {
namespace {

TEST(Agents, SacAndDgpqAreDescribed) {
  EXPECT_EQ(agent_names(), (std::vector<std::string>{"sac", "dgpq"}));
  const AgentDescriptor& sac = agent_descriptor("sac");
  EXPECT_FALSE(sac.discrete_actions);
  EXPECT_EQ(sac.unit, agent::ProgressUnit::step);
  EXPECT_EQ(sac.fields, FieldScope::sac);
  EXPECT_TRUE(sac.guided);
  EXPECT_EQ(sac.default_eval_every, 5000);
  const AgentDescriptor& dgpq = agent_descriptor("dgpq");
  EXPECT_TRUE(dgpq.discrete_actions);
  EXPECT_EQ(dgpq.unit, agent::ProgressUnit::episode);
  EXPECT_EQ(dgpq.fields, FieldScope::dgpq);
  EXPECT_FALSE(dgpq.guided);
  EXPECT_EQ(dgpq.default_eval_every, 2);
  EXPECT_EQ(&agent_for_actions(false), &sac);
  EXPECT_EQ(&agent_for_actions(true), &dgpq);
  EXPECT_EQ(find_agent("ppo"), nullptr);
  try {
    agent_descriptor("ppo");
    ADD_FAILURE() << "no error";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "agent must be sac or dgpq (got 'ppo')");
  }
}

TEST(Agents, TheBudgetIsInTheLearnersUnit) {
  RunConfig sac;
  sac.task = "dcmotor";
  sac.steps = 1234;
  sac.episodes = 7;  // not SAC's unit
  EXPECT_EQ(training_budget(sac), 1234);
  EXPECT_EQ(agent_descriptor("sac").progress(1234, 7), 1234);

  RunConfig dgpq;
  dgpq.task = "dcmotor-discrete";
  dgpq.agent = "dgpq";
  dgpq.steps = 1000;
  EXPECT_THROW(training_budget(dgpq), InvalidArgument);  // episodes come with resolving
  const RunConfig resolved_dgpq = resolved(dgpq, task::builtin_task("dcmotor-discrete"));
  EXPECT_EQ(training_budget(resolved_dgpq), 10);  // steps / T = 1000 / 100
  EXPECT_EQ(agent_descriptor("dgpq").progress(1234, 7), 7);
}

TEST(Agents, FieldsBelongToTheirAgent) {
  RunConfig c;
  c.task = "dcmotor";
  EXPECT_TRUE(field_applies(FieldScope::common, c));
  EXPECT_TRUE(field_applies(FieldScope::sac, c));
  EXPECT_FALSE(field_applies(FieldScope::dgpq, c));
  EXPECT_TRUE(field_applies(FieldScope::guided, c));  // guide = auto, the default
  c.guide = "none";
  EXPECT_FALSE(field_applies(FieldScope::guided, c));
  c.guide = "witnesses";
  EXPECT_TRUE(field_applies(FieldScope::guided, c));
  c.agent = "dgpq";
  EXPECT_FALSE(field_applies(FieldScope::sac, c));
  EXPECT_TRUE(field_applies(FieldScope::dgpq, c));
  EXPECT_FALSE(field_applies(FieldScope::guided, c));
  EXPECT_THROW(c.validate(), InvalidArgument);  // witnesses guide SAC only
  c.guide = "auto";
  EXPECT_NO_THROW(c.validate());  // auto is no guide for DGPQ
  c.agent = "ppo";
  EXPECT_TRUE(field_applies(FieldScope::common, c));
  EXPECT_FALSE(field_applies(FieldScope::sac, c));
  EXPECT_FALSE(field_applies(FieldScope::dgpq, c));
}

TEST(Agents, UnresolvedFieldNamesWhatResolvingFills) {
  RunConfig c;
  c.task = "dcmotor";
  EXPECT_EQ(unresolved_field(c), "deadline");
  const RunConfig r = resolved(c, task::builtin_task("dcmotor"));
  EXPECT_EQ(unresolved_field(r), "");
  // Guided by default: its learner derives the target entropy from its witnesses.
  EXPECT_EQ(r.guide, "witnesses");
  EXPECT_FALSE(r.target_entropy.has_value());
  c.guide = "none";
  RunConfig no_entropy = resolved(c, task::builtin_task("dcmotor"));
  EXPECT_EQ(no_entropy.target_entropy, -1.0);
  no_entropy.target_entropy.reset();
  EXPECT_EQ(unresolved_field(no_entropy), "target-entropy");
  RunConfig d;
  d.task = "dcmotor-discrete";
  d.agent = "dgpq";
  RunConfig rd = resolved(d, task::builtin_task("dcmotor-discrete"));
  EXPECT_EQ(unresolved_field(rd), "");
  rd.episodes.reset();
  EXPECT_EQ(unresolved_field(rd), "episodes");
  rd.gamma.reset();
  EXPECT_EQ(unresolved_field(rd), "gamma");
}

}  // namespace
}  // namespace dsrl::run
