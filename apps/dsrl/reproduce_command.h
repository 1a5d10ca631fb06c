#pragma once
// The `dsrl reproduce` subcommand is shared: commands_reproduce.cpp attaches table1/table2 and
// commands_pac.cpp attaches pac. CLI11 may create a subcommand only once, and the registration
// order of the two files is not fixed, so both go through this function.

#include <CLI/CLI.hpp>

namespace dsrl::cli {

/// Returns the `reproduce` subcommand of `app`, creating it on first use.
inline CLI::App* reproduce_command(CLI::App& app) {
  // CLI11 2.1 (Debian's) has no get_subcommand_no_throw; a filtered search does the same.
  const auto found =
      app.get_subcommands([](CLI::App* sub) { return sub->get_name() == "reproduce"; });
  if (!found.empty()) return found.front();
  CLI::App* reproduce =
      app.add_subcommand("reproduce", "Reproduce the paper's experiments (tables, PAC checks)");
  reproduce->require_subcommand(1);
  return reproduce;
}

}  // namespace dsrl::cli
