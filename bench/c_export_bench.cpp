// Nanoseconds per call of the C export (controller::to_c) of a 64-64 and a 256-256 SAC policy on
// the attitude task (6 states, 3 torques, plain observations), compiled by the system C compiler
// with -O2 for the host (-march=native) and with -O2 -march=x86-64 (no vector extensions beyond
// SSE2), loaded with dlopen. The generated code and libraries live in a temporary folder that is
// removed at exit.

#include <benchmark/benchmark.h>
#include <dlfcn.h>
#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <stdexcept>

#include "dsrl/controller/formats.h"
#include "dsrl/controller/sac_export.h"
#include "dsrl/task/registry.h"

namespace {

using ActFunction = void (*)(const float*, float*);

class Workspace {
 public:
  Workspace() {
    std::string pattern = (std::filesystem::temp_directory_path() / "dsrl-c-bench-XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    dir_ = pattern;
  }
  ~Workspace() {
    for (auto& [key, handle] : handles_) dlclose(handle);
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }

  ActFunction load(int width, const std::string& march) {
    const std::string key = fmt::format("{}_{}", width, march);
    if (!handles_.contains(key)) {
      dsrl::env::EnvConfig config;
      config.observation = dsrl::env::ObservationKind::plain;
      const dsrl::env::Env env(dsrl::task::builtin_task("attitude"), config);
      dsrl::nn::Mlp<float> actor(env.observation_dim(), {width, width}, 2 * env.action_dim());
      dsrl::Rng rng(1);
      actor.init_default(rng);
      const auto code = dsrl::controller::to_c(dsrl::controller::export_sac_policy(actor, env), env.task(),
                                              "policy");
      const std::string folder = (dir_ / key).string();
      std::filesystem::create_directory(folder);
      dsrl::controller::write_c(code, folder);
      const std::string library = folder + "/policy.so";
      const std::string command = fmt::format("cc -std=c99 -O2 -march={} -shared -fPIC '{}/policy.c' -lm -o '{}'",
                                              march, folder, library);
      if (std::system(command.c_str()) != 0) throw std::runtime_error("failed: " + command);
      void* handle = dlopen(library.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (handle == nullptr) throw std::runtime_error(dlerror());
      handles_[key] = handle;
    }
    return reinterpret_cast<ActFunction>(dlsym(handles_[key], "policy_act"));
  }

 private:
  std::filesystem::path dir_;
  std::map<std::string, void*> handles_;
};

Workspace& workspace() {
  static Workspace w;
  return w;
}

void BM_CExportAct(benchmark::State& state, int width, const char* march) {
  const ActFunction act = workspace().load(width, march);
  float obs[6] = {0.1f, -0.2f, 0.3f, -0.4f, 0.5f, -0.6f};
  float out[3];
  for (auto _ : state) {
    benchmark::DoNotOptimize(obs);
    act(obs, out);
    benchmark::DoNotOptimize(out);
    benchmark::ClobberMemory();
  }
  // 2 per weight, 1 per bias, 2 per output of the box map.
  const double flops = 2.0 * (6 * width + width * width + width * 3) + (2 * width + 3) + 2 * 3;
  state.counters["FLOP/s"] = benchmark::Counter(flops, benchmark::Counter::kIsIterationInvariantRate);
}

BENCHMARK_CAPTURE(BM_CExportAct, w64_native, 64, "native");
BENCHMARK_CAPTURE(BM_CExportAct, w64_x86_64, 64, "x86-64");
BENCHMARK_CAPTURE(BM_CExportAct, w256_native, 256, "native");
BENCHMARK_CAPTURE(BM_CExportAct, w256_x86_64, 256, "x86-64");

}  // namespace
