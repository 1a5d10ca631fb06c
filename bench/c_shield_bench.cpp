// The C shield's decision time per control step (NAME_shield_step of `dsrl export --format c
// --shield`, the network's own call included) set against the control period dt: on the DC motor,
// the attitude task and the continuous example task files, with a random 64-64 network as the
// controller and a witness as the first plan (the worst case: most steps roll the controller out
// and replay the fallback). The code is compiled by the system C compiler (-std=c99 -O2) into a
// shared library and called through dlopen. Each iteration plays one shielded episode of the model
// from the next of 16 initial states with a witness; the counters are the median, p99 and maximum
// of the thread's CPU time per step, in seconds, dt, and p99 / dt.

#include <benchmark/benchmark.h>
#include <dlfcn.h>
#include <fmt/format.h>
#include <time.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "dsrl/controller/formats.h"
#include "dsrl/controller/sac_export.h"
#include "dsrl/eval/evaluate.h"
#include "dsrl/eval/witness.h"
#include "dsrl/shield/c_export.h"
#include "dsrl/task/registry.h"
#include "shield_bench_tasks.h"

namespace {

// One static shield and two calls around it, so the benchmark needs no struct layout.
const char* kDriver = R"C(
#include "sh.h"
static sh_shield s;
int bench_reset(const double* x0, const double* plan) { return sh_shield_reset(&s, x0, plan); }
int bench_step(const double* x, double* u) { return sh_shield_step(&s, x, u); }
int bench_plant(const double* x, const double* u, double* x_next) { return sh_plant_step(x, u, x_next); }
)C";

using Reset = int (*)(const double*, const double*);
using Step = int (*)(const double*, double*);
using Plant = int (*)(const double*, const double*, double*);

double thread_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// args: task index
void BM_CShieldStep(benchmark::State& state) {
  const dsrl::task::Task task = dsrl::task::load_task(shield_bench_tasks()[static_cast<std::size_t>(state.range(0))]);
  dsrl::env::EnvConfig config;
  config.observation = dsrl::env::ObservationKind::rmdp_compact;
  const dsrl::env::Env env(task, config);
  dsrl::nn::Mlp<float> actor(env.observation_dim(), {64, 64}, 2 * env.action_dim());
  dsrl::Rng rng(1);
  actor.init_default(rng);
  std::string pattern = (std::filesystem::temp_directory_path() / "dsrl-c-shield-bench-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  const std::filesystem::path dir = pattern;
  dsrl::controller::write_c(dsrl::shield::to_c_shield(dsrl::controller::export_sac_policy(actor, env), task, "sh"),
                            dir.string());
  dsrl::controller::write_text_file((dir / "driver.c").string(), kDriver);
  const std::string library = (dir / "sh.so").string();
  const std::string command = fmt::format("cc -std=c99 -O2 -shared -fPIC -I'{0}' '{0}/driver.c' '{0}/sh.c' -lm -o '{1}'",
                                          dir.string(), library);
  if (std::system(command.c_str()) != 0) throw std::runtime_error("failed: " + command);
  void* handle = dlopen(library.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) throw std::runtime_error(dlerror());
  const auto reset = reinterpret_cast<Reset>(dlsym(handle, "bench_reset"));
  const auto step = reinterpret_cast<Step>(dlsym(handle, "bench_step"));
  const auto plant = reinterpret_cast<Plant>(dlsym(handle, "bench_plant"));

  const int T = env.deadline(), m = env.action_dim();
  std::vector<dsrl::Vector> states;
  std::vector<std::vector<double>> plans;
  for (const dsrl::Vector& x0 : dsrl::eval::evaluation_states(task, 64, 7)) {
    dsrl::eval::WitnessQuery query;
    query.state = x0;
    query.steps_left = T;
    const dsrl::eval::PointResult r = dsrl::eval::search_witness(task, query, rng);
    if (r.status != dsrl::eval::PointStatus::witness) continue;
    std::vector<double> plan;
    for (const dsrl::Vector& u : r.actions) plan.insert(plan.end(), u.data(), u.data() + u.size());
    states.push_back(x0);
    plans.push_back(plan);
    if (states.size() == 16) break;
  }
  if (states.empty()) throw std::runtime_error("no witness for the benchmark's states");
  std::vector<double> seconds;
  std::size_t i = 0, interventions = 0;
  std::vector<double> x(static_cast<std::size_t>(task.state_dim())), next(x.size()), u(static_cast<std::size_t>(m));
  for (auto _ : state) {
    const std::size_t e = i++ % states.size();
    std::copy(states[e].data(), states[e].data() + states[e].size(), x.begin());
    reset(x.data(), plans[e].data());
    for (int t = 0; t < T; ++t) {
      const double start = thread_seconds();
      const int code = step(x.data(), u.data());
      seconds.push_back(thread_seconds() - start);
      interventions += code == 1;
      if (!plant(x.data(), u.data(), next.data())) break;
      x.swap(next);
    }
  }
  std::sort(seconds.begin(), seconds.end());
  auto at = [&](double q) { return seconds[std::min(seconds.size() - 1, static_cast<std::size_t>(q * static_cast<double>(seconds.size())))]; };
  state.counters["cpu_median_s"] = at(0.5);
  state.counters["cpu_p99_s"] = at(0.99);
  state.counters["cpu_max_s"] = seconds.back();
  state.counters["dt_s"] = task.dt();
  state.counters["cpu_p99_over_dt"] = at(0.99) / task.dt();
  state.counters["interventions"] = static_cast<double>(interventions) / static_cast<double>(seconds.size());
  state.SetLabel(task.name() + ", random 64-64 network, witness first plan");
  dlclose(handle);
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
}
BENCHMARK(BM_CShieldStep)->DenseRange(0, shield_bench_task_count() - 1)->Iterations(16)->Unit(benchmark::kMillisecond);

}  // namespace
