#pragma once
// Options that eval, rollout and simulate share for the shield around the controller
// (docs/SHIELD.md): --shield, --shield-budget, --shield-search and --margin.

#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "dsrl/shield/shield.h"

namespace dsrl::cli {

struct ShieldOptions {
  bool on = false;
  std::string budget, search = "on";
  double margin = 0.0;

  shield::ShieldConfig config() const {
    shield::ShieldConfig c;
    if (!budget.empty()) c.step_budget = shield::parse_budget(budget);
    c.search = search == "on";
    c.margin = margin;
    return c;
  }
};

inline void add_shield_options(CLI::App* cmd, const std::shared_ptr<ShieldOptions>& o) {
  cmd->add_flag("--shield", o->on,
                "Put the controller behind the deadline-safe shield (docs/SHIELD.md): it keeps a fallback plan "
                "and applies it where the controller's action leaves no deadline-safe continuation");
  cmd->add_option("--shield-budget", o->budget,
                  "The shield's per-step witness search: N iterations (one start), or a time such as 5ms or "
                  "0.01s (default 30 iterations, 2 starts)");
  cmd->add_option("--shield-search", o->search,
                  "on: witness searches (the first plan, and per step when the cheaper checks fail); off: the "
                  "first plan is the controller's own rollout if deadline-safe (as the C export)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd->add_option("--margin", o->margin,
                  "The shield judges with the target shrunk, the unsafe sets grown and the state limit shrunk "
                  "by this distance (a plant it does not know exactly)")
      ->capture_default_str();
}

}  // namespace dsrl::cli
