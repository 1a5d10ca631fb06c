// The witnesses that teach a guided SAC run (guide.h).

#include "dsrl/run/guide.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <span>

#include "dsrl/core/error.h"
#include "dsrl/eval/optimal.h"
#include "dsrl/eval/witness.h"

namespace dsrl::run {

namespace {

// A stream of the run's seed that none of the learner's streams is (they are splits of Rng(seed)).
constexpr std::uint64_t kGuideStream = 0x67756964655f7331ULL;

eval::SearchBudget search_budget(const RunConfig& config) {
  eval::SearchBudget budget;
  budget.max_starts = config.guide_starts;
  budget.max_iterations = config.guide_iterations;
  return budget;
}

class WitnessDemonstrator final : public agent::Demonstrator {
 public:
  WitnessDemonstrator(const task::Task& task, eval::SearchBudget budget)
      : task_(task), budget_(budget) {}

  bool continuation(const Vector& state, int steps_left, bool reached,
                    std::span<const Vector> warm_start, Rng& rng,
                    std::vector<Vector>& inputs) override {
    query_.state = state;
    query_.steps_left = steps_left;
    query_.reached = reached;
    query_.warm_start.assign(warm_start.begin(), warm_start.end());
    eval::PointResult r = eval::search_witness(task_, query_, rng, budget_);
    if (r.status != eval::PointStatus::witness) return false;
    inputs = std::move(r.actions);
    return true;
  }

 private:
  task::Task task_;
  eval::SearchBudget budget_;
  eval::WitnessQuery query_;
};

}  // namespace

DemonstrationSearch search_demonstrations(const RunConfig& config, const task::Task& task) {
  require(config.deadline.has_value(), "guide: the config must be resolved");
  const auto start = std::chrono::steady_clock::now();
  eval::OptimalConfig search;
  search.deadline = config.deadline;
  search.points = config.guide_points;
  search.seed = config.seed ^ kGuideStream;
  search.threads = 2;
  search.budget = search_budget(config);
  const eval::OptimalResult bracket = eval::optimal_bracket(task, search);
  DemonstrationSearch out;
  out.points = bracket.points;
  for (const eval::PointResult& p : bracket.per_point) {
    if (p.status != eval::PointStatus::witness) continue;
    out.demonstrations.push_back({p.initial_state, p.actions});
  }
  out.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

std::string no_witness_text(const RunConfig& config, const task::Task& task, int points) {
  return fmt::format("the witness search found no witness on {} states of task '{}' at T = {} "
                     "({} starts of {} iterations each)",
                     points, task.name(), *config.deadline, config.guide_starts,
                     config.guide_iterations);
}

agent::SacGuide sac_guide(const RunConfig& config, const task::Task& task,
                          std::vector<agent::Demonstration> demonstrations) {
  agent::SacGuide guide;
  guide.enabled = true;
  guide.config.curriculum_share = config.curriculum_share;
  guide.config.corrections = config.corrections;
  guide.demonstrations = std::move(demonstrations);
  if (config.corrections) {
    // A failed episode's probes share one state's budget of the initial search.
    eval::SearchBudget budget = search_budget(config);
    budget.max_starts = std::max(1, budget.max_starts / guide.config.correction_probes);
    guide.demonstrator = std::make_shared<WitnessDemonstrator>(task, budget);
  }
  return guide;
}

}  // namespace dsrl::run
