#pragma once
// How the command-line front end is put together: each apps/dsrl/commands_*.cpp file registers
// the subcommands of one group with DSRL_REGISTER_COMMANDS, so adding a group touches no other file.
// Handlers throw dsrl::Error (or any std::exception) on failure; main() turns it into one line on
// stderr and a non-zero exit.

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "dsrl/core/text.h"

namespace dsrl::cli {

using AddCommands = void (*)(CLI::App& app);

/// Adds a group; called from static initialisers (see DSRL_REGISTER_COMMANDS). Groups are added
/// to the app sorted by `order`, so `dsrl --help` lists them in a stable order.
bool register_command_group(int order, AddCommands add);

/// Prints one JSON object on stdout followed by a newline.
void print_json(const nlohmann::json& object);

}  // namespace dsrl::cli

#define DSRL_CONCAT_INNER(a, b) a##b
#define DSRL_CONCAT(a, b) DSRL_CONCAT_INNER(a, b)
#define DSRL_REGISTER_COMMANDS(order, function)                               \
  namespace {                                                                 \
  const bool DSRL_CONCAT(dsrl_registered_, __LINE__) =                        \
      ::dsrl::cli::register_command_group(order, function);                   \
  }
