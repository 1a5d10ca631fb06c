// The shield's guarantee as a property (docs/SHIELD.md): on every built-in task and every example
// task file, from every initial state where the first plan was found, the shielded closed loop is
// deadline-safe under the model, whatever the controller: a random one and one that does nothing.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "dsrl/core/error.h"
#include "dsrl/shield/shielded_episodes.h"
#include "dsrl/task/registry.h"

namespace dsrl::shield {
namespace {

std::vector<std::string> every_task() {
  std::vector<std::string> names = task::builtin_task_names();
  for (const auto& entry : std::filesystem::directory_iterator(std::string(DSRL_SOURCE_DIR) + "/docs/examples"))
    if (entry.path().extension() == ".toml") names.push_back(entry.path().string());
  return names;
}

class Guarantee : public ::testing::TestWithParam<std::string> {};

TEST_P(Guarantee, EveryGuaranteedEpisodeIsDeadlineSafe) {
  const env::Env env(task::load_task(GetParam()), env::EnvConfig{});
  if (env.discrete_actions()) {
    env::ZeroPolicy zero(env.task().actions());
    EXPECT_THROW(Shield(env, zero, ShieldConfig{}), InvalidArgument);
    return;
  }
  const std::vector<Vector> states = eval::evaluation_states(env.task(), 4, 17);
  ShieldConfig config;
  config.initial_budget.max_starts = 4;
  int guaranteed = 0;
  for (std::size_t i = 0; i < states.size(); ++i) {
    Rng actions(100 + i);
    env::RandomPolicy random(env.task().actions(), actions);
    env::ZeroPolicy zero(env.task().actions());
    for (env::Policy* controller : {static_cast<env::Policy*>(&random), static_cast<env::Policy*>(&zero)}) {
      Rng rng(i);
      const ShieldedEpisode e = run_shielded(env, *controller, states[i], config, rng);
      if (e.source == PlanSource::none) continue;
      ++guaranteed;
      EXPECT_TRUE(e.episode.deadline_safe) << "state " << i << " (" << e.interventions() << " interventions)";
      EXPECT_EQ(static_cast<int>(e.checks.size()), env.deadline());
    }
  }
  RecordProperty("guaranteed", guaranteed);
}

INSTANTIATE_TEST_SUITE_P(AllTasks, Guarantee, ::testing::ValuesIn(every_task()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           const std::filesystem::path path(info.param);
                           std::string name = path.extension() == ".toml" ? "example_" + path.stem().string()
                                                                          : info.param;
                           for (char& c : name)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return name;
                         });

}  // namespace
}  // namespace dsrl::shield
