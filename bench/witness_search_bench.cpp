// One witness search from a state with k steps left (eval::search_witness), at the default budget:
// cold from the initial box of the swing-up pendulum (T = 60, a nonlinear ODE: finite-difference
// Jacobians) and of the DC motor (linear: relaxation and QP seeds), and warm from the previous
// step's witness shifted by one step, as a run-time shield or a guided learner calls it. Each
// iteration searches from the next of 64 states drawn once.

#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "dsrl/env/rollout.h"
#include "dsrl/eval/witness.h"
#include "dsrl/task/registry.h"
#include "dsrl/task/toml.h"

namespace {

const std::string kPendulum =
    std::string(DSRL_SOURCE_DIR) + "/docs/examples/pendulum-swing.toml";

dsrl::task::Task bench_task(int which) {
  return which == 0 ? dsrl::task::task_from_toml_file(kPendulum)
                    : dsrl::task::builtin_task("dcmotor");
}

std::vector<dsrl::Vector> draw_states(const dsrl::task::Task& task) {
  dsrl::Rng rng(7);
  std::vector<dsrl::Vector> states(64, dsrl::Vector(task.state_dim()));
  for (dsrl::Vector& s : states) task.initial().sample(rng, s);
  return states;
}

// arg: 0 pendulum-swing, 1 dcmotor
void BM_WitnessCold(benchmark::State& state) {
  const dsrl::task::Task task = bench_task(static_cast<int>(state.range(0)));
  const std::vector<dsrl::Vector> states = draw_states(task);
  dsrl::Rng rng(1);
  dsrl::eval::WitnessQuery query;
  query.steps_left = task.deadline();
  std::size_t i = 0, found = 0, calls = 0;
  for (auto _ : state) {
    query.state = states[i++ % states.size()];
    found += dsrl::eval::search_witness(task, query, rng).status == dsrl::eval::PointStatus::witness;
    ++calls;
  }
  state.counters["found"] = static_cast<double>(found) / static_cast<double>(calls);
}

// From step 1 of a witness with T - 1 steps left, warm-started by the witness shifted by one.
void BM_WitnessWarmShifted(benchmark::State& state) {
  const dsrl::task::Task task = bench_task(static_cast<int>(state.range(0)));
  const std::vector<dsrl::Vector> states = draw_states(task);
  dsrl::Rng rng(1);
  std::vector<dsrl::eval::WitnessQuery> queries;
  for (const dsrl::Vector& s : states) {
    dsrl::eval::WitnessQuery q;
    q.state = s;
    q.steps_left = task.deadline();
    const dsrl::eval::PointResult r = dsrl::eval::search_witness(task, q, rng);
    if (r.status != dsrl::eval::PointStatus::witness) continue;
    q.state = dsrl::env::simulate(task, s, std::span(r.actions.data(), 1)).states[1];
    q.steps_left = task.deadline() - 1;
    q.warm_start = dsrl::eval::shift_plan(r.actions);
    queries.push_back(q);
  }
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(dsrl::eval::search_witness(task, queries[i++ % queries.size()], rng));
  }
}

BENCHMARK(BM_WitnessCold)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WitnessWarmShifted)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
