// The run configuration: TOML in and out, resolution of the defaults that depend on the task,
// validation messages, the identity hash and its roles.

#include "dsrl/run/config.h"

#include <gtest/gtest.h>

#include "dsrl/core/error.h"
#include "dsrl/task/registry.h"

namespace dsrl::run {
namespace {

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(RunConfig, WritesListsAndNumbersAsTheDocsShowThem) {
  RunConfig c;
  c.task = "dcmotor";
  c.hidden = {64, 64};
  c.lr = 1e-3;
  const std::string text = to_toml(c);
  EXPECT_NE(text.find("hidden = [64, 64]\n"), std::string::npos) << text;
  EXPECT_NE(text.find("lr = 0.001\n"), std::string::npos) << text;
  EXPECT_NE(text.find("ent-coef = 1.0\n"), std::string::npos) << text;  // a float, not an integer
  EXPECT_NE(text.find("task = \"dcmotor\"\n"), std::string::npos) << text;
  EXPECT_EQ(text.find("epsilon1"), std::string::npos) << "a SAC run lists no DGPQ fields";
  EXPECT_EQ(text.find("deadline"), std::string::npos) << "an unset optional is left out";
}

TEST(RunConfig, TomlRoundTripIsTheSameText) {
  RunConfig c;
  c.task = "a \"quoted\" name.toml";
  c.deadline = 20;
  c.hidden = {8, 16, 8};
  c.gamma = 0.97;
  c.lr = 3.3e-5;
  c.fixed_ent_coef = true;
  const std::string text = to_toml(c, "a comment");
  const RunConfig back = from_toml(text, "round trip");
  EXPECT_EQ(to_toml(back, "a comment"), text);
  EXPECT_EQ(back.deadline, 20);
  EXPECT_EQ(back.hidden, (std::vector<int>{8, 16, 8}));
  c.agent = "dgpq";
  c.feature_weights = {1, 0.5};
  EXPECT_EQ(to_toml(from_toml(to_toml(c), "dgpq")), to_toml(c));
}

TEST(RunConfig, RewardVariantFieldsRoundTrip) {
  RunConfig c;
  c.task = "dcmotor";
  c.reward = "stl";
  c.stl_variant = "predicate-normalized";
  c.termination_penalty = false;
  const std::string text = to_toml(c);
  EXPECT_NE(text.find("stl-variant = \"predicate-normalized\"\n"), std::string::npos) << text;
  EXPECT_NE(text.find("termination-penalty = false\n"), std::string::npos) << text;
  const RunConfig back = from_toml(text, "round trip");
  EXPECT_EQ(back.stl_variant, "predicate-normalized");
  EXPECT_EQ(back.termination_penalty, false);
  EXPECT_EQ(to_toml(back), text);
  // Resolved: the defaults are written out where they apply, and nowhere else.
  RunConfig r;
  r.task = "dcmotor";
  r.reward = "stl";
  const RunConfig rr = resolved(r, task::builtin_task("dcmotor"));
  EXPECT_EQ(rr.stl_variant, "prefix");
  EXPECT_EQ(rr.termination_penalty, true);
  r.reward = "ds";
  const RunConfig rd = resolved(r, task::builtin_task("dcmotor"));
  EXPECT_FALSE(rd.stl_variant.has_value());
  EXPECT_FALSE(rd.termination_penalty.has_value());
}

TEST(RunConfig, ReadingNamesTheSourceAndTheKey) {
  EXPECT_EQ(message_of([] { from_toml("batchsize = 3\n", "my.toml"); }),
            "my.toml: unknown key 'batchsize' (keys are the option names of dsrl train, e.g. "
            "buffer-size)");
  EXPECT_EQ(message_of([] { from_toml("batch = \"big\"\n", "my.toml"); }),
            "my.toml: 'batch' must be a whole number");
  EXPECT_EQ(message_of([] { from_toml("hidden = [64, 6.5]\n", "my.toml"); }),
            "my.toml: 'hidden' must be a whole number");
  EXPECT_EQ(message_of([] { from_toml("seed = -1\n", "my.toml"); }),
            "my.toml: 'seed' must be a whole number >= 0");
  EXPECT_THROW(from_toml("batch = \n", "my.toml"), ParseError);
  // Lists also come as the command line writes them.
  EXPECT_EQ(from_toml("hidden = \"32,16\"\n", "x").hidden, (std::vector<int>{32, 16}));
}

TEST(RunConfig, SetFieldTakesTomlValues) {
  RunConfig c;
  set_field(c, "hidden", "[4, 4]");
  set_field(c, "reward", "\"stl\"");
  set_field(c, "deadline", "12");
  set_field(c, "fixed-ent-coef", "true");
  EXPECT_EQ(c.hidden, (std::vector<int>{4, 4}));
  EXPECT_EQ(c.reward, "stl");
  EXPECT_EQ(c.deadline, 12);
  EXPECT_TRUE(c.fixed_ent_coef);
  EXPECT_THROW(set_field(c, "hiddn", "[4]"), InvalidArgument);
  EXPECT_THROW(set_field(c, "batch", "\"x\""), InvalidArgument);
}

TEST(RunConfig, ValidateNamesTheField) {
  struct Case {
    std::function<void(RunConfig&)> change;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {[](RunConfig& c) { c.task.clear(); }, "--task is required"},
      {[](RunConfig& c) { c.agent = "ppo"; }, "agent must be sac or dgpq (got 'ppo')"},
      {[](RunConfig& c) { c.deadline = 0; }, "deadline must be >= 1 (got 0)"},
      {[](RunConfig& c) { c.reward = "fast"; }, "unknown reward 'fast'"},
      {[](RunConfig& c) { c.obs = "pixels"; }, "unknown observation 'pixels'"},
      {[](RunConfig& c) { c.batch = 0; }, "batch must be >= 1, got 0"},
      {[](RunConfig& c) { c.threads = 3; }, "threads must be 1 or 2, got 3"},
      {[](RunConfig& c) { c.eval_every = 0; }, "eval-every must be >= 1 (got 0)"},
      {[](RunConfig& c) { c.fail_reward = 20; }, "reach-reward (10) must be finite and exceed"},
      {[](RunConfig& c) { c.hidden = {0}; }, "hidden: layer sizes must be in 1..65536 (got 0)"},
      {[](RunConfig& c) { c.sigma2_tol = 0; }, "sigma2-tol must be > 0 (got 0)"},
      {[](RunConfig& c) { c.reward = "stl"; c.stl_variant = "dense"; },
       "unknown STL reward variant 'dense'"},
      {[](RunConfig& c) { c.stl_variant = "prefix"; }, "stl-variant applies to the reward stl"},
      {[](RunConfig& c) { c.termination_penalty = true; },
       "termination-penalty applies to the rewards with a per-step cost"},
  };
  for (const Case& k : cases) {
    RunConfig c;
    c.task = "dcmotor";
    k.change(c);
    EXPECT_NE(message_of([&] { c.validate(); }).find(k.expected), std::string::npos)
        << k.expected << " / " << message_of([&] { c.validate(); });
  }
}

TEST(RunConfig, ResolvedFillsTheTaskDependentDefaults) {
  RunConfig c;
  c.task = "dcmotor";
  c.reward = "ds";
  c.obs = "rmdp";
  const RunConfig r = resolved(c, task::builtin_task("dcmotor"));
  EXPECT_EQ(r.deadline, 15);
  EXPECT_EQ(r.gamma, 1.0);  // ds with time in the observation
  EXPECT_EQ(r.eval_every, 5000);
  EXPECT_EQ(r.guide, "witnesses");    // auto, for SAC
  EXPECT_FALSE(r.target_entropy.has_value());  // a guided learner derives it from its witnesses
  c.guide = "none";
  EXPECT_EQ(resolved(c, task::builtin_task("dcmotor")).target_entropy, -1.0);
  c.obs = "plain";
  EXPECT_EQ(resolved(c, task::builtin_task("dcmotor")).gamma, 0.99);
  RunConfig d;
  d.task = "dcmotor-discrete";
  d.agent = "dgpq";
  d.steps = 1000;
  const RunConfig rd = resolved(d, task::builtin_task("dcmotor-discrete"));
  EXPECT_EQ(rd.episodes, 10);  // steps / T = 1000 / 100
  EXPECT_EQ(rd.eval_every, 2);
  EXPECT_FALSE(rd.target_entropy.has_value());
}

TEST(RunConfig, HashCoversResultAndBudgetFieldsOnly) {
  RunConfig a;
  a.task = "dcmotor";
  RunConfig b = a;
  b.threads = 2;
  b.checkpoint_every = 7;
  EXPECT_EQ(identity_hash(a), identity_hash(b));
  b.steps = 5;
  EXPECT_NE(identity_hash(a), identity_hash(b));
  EXPECT_EQ(result_hash(a), result_hash(b));
  b.lr = 0.1;
  EXPECT_NE(result_hash(a), result_hash(b));
  EXPECT_EQ(identity_hash(a).size(), 16u);
  EXPECT_EQ(result_differences(a, b), (std::vector<std::string>{"lr: 0.001 vs 0.1"}));
  RunConfig c = a;
  c.epsilon1 = 0.5;  // a DGPQ field does not change a SAC run
  EXPECT_EQ(identity_hash(a), identity_hash(c));
}

}  // namespace
}  // namespace dsrl::run
