#pragma once
// Runs the dsrl binary (path from $DSRL_BINARY, set by CTest) and captures what it prints.

#include <string>

#include "support/scratch.h"

namespace dsrl::testing {

struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

/// Runs `dsrl <arguments>` through the shell (arguments are passed as written) in `directory`
/// (the current one if empty). With timeout_seconds > 0 it runs under timeout(1): killed past it,
/// exit_code 124 (137 if it ignored the first signal).
CommandResult run_dsrl(const std::string& arguments, const std::string& directory = "",
                       int timeout_seconds = 0);

/// The whole content of a file ("" if it cannot be read).
std::string read_file(const std::string& path);


}  // namespace dsrl::testing
