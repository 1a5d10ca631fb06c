// dsrl bench sac-update: SAC updates per second on a filled replay buffer, the figure to
// set beside PyTorch's with bench/compare_pytorch.sh.

#include <fmt/format.h>

#include <memory>
#include <string>

#include "command.h"
#include "dsrl/agent/sac_benchmark.h"
#include "dsrl/core/error.h"
#include "dsrl/nn/cpu.h"

namespace dsrl::cli {
namespace {

struct BenchSettings {
  int obs = 3, act = 1, batch = 256, threads = 1;
  std::string hidden = "256,256";
  double seconds = 3.0;
  std::uint64_t seed = 0;
  bool json = false;
};

void run_sac_update(const BenchSettings& o) {
  require(o.obs >= 1 && o.act >= 1, "bench sac-update: --obs and --act must be >= 1");
  require(o.seconds > 0 && o.seconds <= 3600, "bench sac-update: --seconds must be in (0, 3600]");
  agent::SacConfig config;
  config.hidden.clear();
  for (double v : parse_number_list(o.hidden, "--hidden")) {
    require(v >= 1 && v == static_cast<int>(v), "--hidden: layer sizes must be whole numbers >= 1");
    config.hidden.push_back(static_cast<int>(v));
  }
  config.batch_size = o.batch;
  config.threads = o.threads;
  config.validate();
  const std::string cpu(nn::cpu_path_name(nn::active_cpu_path()));  // refuses a bad DSRL_CPU
  Rng rng(o.seed);
  const agent::SacUpdateMeasurement m = agent::measure_sac_update(o.obs, o.act, config, o.seconds, rng);
  const double rate = m.updates_per_s, gflops = rate * m.flops_per_update * 1e-9;
  if (o.json) {
    print_json({{"updates_per_s", rate},
                {"cpu", cpu},
                {"gflops", gflops},
                {"obs", o.obs},
                {"act", o.act},
                {"hidden", config.hidden},
                {"batch", o.batch},
                {"threads", o.threads},
                {"updates", m.updates},
                {"seconds", m.seconds},
                {"mflop_per_update", m.flops_per_update * 1e-6}});
  } else {
    fmt::print(
        "sac-update obs={} act={} hidden={} batch={} threads={} cpu={}: {:.1f} updates/s, {:.1f} "
        "GFLOP/s ({:.2f} MFLOP per update)\n",
        o.obs, o.act, o.hidden, o.batch, o.threads, cpu, rate, gflops, m.flops_per_update * 1e-6);
  }
}

void add_bench(CLI::App& app) {
  CLI::App* bench = nullptr;
  for (CLI::App* sub : app.get_subcommands({}))
    if (sub->get_name() == "bench") bench = sub;
  if (bench == nullptr) {
    bench = app.add_subcommand("bench", "Micro-benchmarks of the learning code");
    bench->require_subcommand(1);
  }
  auto* cmd = bench->add_subcommand("sac-update", "SAC updates per second on a filled buffer");
  auto o = std::make_shared<BenchSettings>();
  cmd->add_option("--obs", o->obs, "Observation size")->capture_default_str();
  cmd->add_option("--act", o->act, "Action size")->capture_default_str();
  cmd->add_option("--hidden", o->hidden, "Hidden layer sizes")->capture_default_str();
  cmd->add_option("--batch", o->batch, "Batch size")->capture_default_str();
  cmd->add_option("--seconds", o->seconds, "Measuring time")->capture_default_str();
  cmd->add_option("--threads", o->threads, "Threads per update (1 or 2)")->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of networks and data")->capture_default_str();
  cmd->add_flag("--json", o->json, "Print one JSON object");
  cmd->callback([o] { run_sac_update(*o); });
}

}  // namespace
}  // namespace dsrl::cli

DSRL_REGISTER_COMMANDS(60, dsrl::cli::add_bench)
