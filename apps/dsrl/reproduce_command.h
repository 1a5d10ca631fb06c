#pragma once
// The `dsrl reproduce` subcommand is shared: commands_reproduce.cpp attaches table1/table2 and
// commands_pac.cpp attaches pac. CLI11 may create a subcommand only once, and the registration
// order of the two files is not fixed, so both go through this function.

#include <CLI/CLI.hpp>

namespace dsrl::cli {

/// Returns the `reproduce` subcommand of `app`, creating it on first use.
inline CLI::App* reproduce_command(CLI::App& app) {
  if (CLI::App* existing = app.get_subcommand_no_throw("reproduce")) return existing;
  CLI::App* reproduce =
      app.add_subcommand("reproduce", "Reproduce the paper's experiments (tables, PAC checks)");
  reproduce->require_subcommand(1);
  return reproduce;
}

}  // namespace dsrl::cli
