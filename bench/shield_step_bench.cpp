// The shield's decision time per control step (shield::Shield::step, the controller's own call
// included) set against the control period dt: on the DC motor, the attitude task and every
// continuous example task file, with a random controller (the shield's worst case: most steps
// need the fallback or a search) and the zero controller. Each iteration plays one shielded
// episode from the next of 16 initial states drawn once; the counters are the median, p99 and
// maximum decision time over all steps played, in seconds, as wall clock and as the thread's CPU
// time (on a shared machine the wall clock includes the waits for a core), dt, and p99 / dt.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <string>
#include <vector>

#include "dsrl/shield/shielded_episodes.h"
#include "dsrl/task/registry.h"
#include "shield_bench_tasks.h"

namespace {

// args: task index, controller (0 random, 1 zero)
void BM_ShieldStep(benchmark::State& state) {
  const dsrl::env::Env env(dsrl::task::load_task(shield_bench_tasks()[static_cast<std::size_t>(state.range(0))]),
                           dsrl::env::EnvConfig{});
  const std::vector<dsrl::Vector> states = dsrl::eval::evaluation_states(env.task(), 16, 7);
  dsrl::Rng actions(3), rng(1);
  dsrl::env::RandomPolicy random(env.task().actions(), actions);
  dsrl::env::ZeroPolicy zero(env.task().actions());
  dsrl::env::Policy& controller = state.range(1) == 0 ? static_cast<dsrl::env::Policy&>(random) : zero;
  const dsrl::shield::ShieldConfig config;
  std::vector<double> seconds, cpu_seconds;
  std::size_t i = 0, interventions = 0, guaranteed = 0, episodes = 0;
  for (auto _ : state) {
    const dsrl::shield::ShieldedEpisode e =
        dsrl::shield::run_shielded(env, controller, states[i++ % states.size()], config, rng);
    seconds.insert(seconds.end(), e.seconds.begin(), e.seconds.end());
    cpu_seconds.insert(cpu_seconds.end(), e.cpu_seconds.begin(), e.cpu_seconds.end());
    interventions += static_cast<std::size_t>(e.interventions());
    guaranteed += e.source != dsrl::shield::PlanSource::none;
    ++episodes;
  }
  const dsrl::shield::TimeStats t = dsrl::shield::time_stats(seconds);
  state.counters["median_s"] = t.median;
  state.counters["p99_s"] = t.p99;
  state.counters["max_s"] = t.max;
  state.counters["dt_s"] = env.task().dt();
  state.counters["p99_over_dt"] = t.p99 / env.task().dt();
  const dsrl::shield::TimeStats c = dsrl::shield::time_stats(cpu_seconds);
  state.counters["cpu_median_s"] = c.median;
  state.counters["cpu_p99_s"] = c.p99;
  state.counters["cpu_max_s"] = c.max;
  state.counters["cpu_p99_over_dt"] = c.p99 / env.task().dt();
  state.counters["interventions"] = static_cast<double>(interventions) / static_cast<double>(seconds.size());
  state.counters["guaranteed"] = static_cast<double>(guaranteed) / static_cast<double>(episodes);
  state.SetLabel(env.task().name() + (state.range(1) == 0 ? ", random controller" : ", zero controller"));
}
BENCHMARK(BM_ShieldStep)
    ->ArgsProduct({benchmark::CreateDenseRange(0, shield_bench_task_count() - 1, 1), {0, 1}})
    ->Iterations(16)
    ->Unit(benchmark::kMillisecond);

}  // namespace
