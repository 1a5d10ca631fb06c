#include "cli_harness.h"

#include <fmt/format.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace dsrl::testing {

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

CommandResult run_dsrl(const std::string& arguments, const std::string& directory,
                       int timeout_seconds) {
  const char* binary = std::getenv("DSRL_BINARY");
  if (binary == nullptr) throw std::runtime_error("DSRL_BINARY is not set (run the tests through ctest)");
  const std::string dir = make_temp_dir();
  const std::string out_path = dir + "/out", err_path = dir + "/err";
  std::string command = directory.empty() ? "" : fmt::format("cd '{}' && ", directory);
  if (timeout_seconds > 0) command += fmt::format("timeout -k 5 {} ", timeout_seconds);
  command += fmt::format("'{}' {} > '{}' 2> '{}' < /dev/null", binary, arguments, out_path, err_path);
  const int status = std::system(command.c_str());
  CommandResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  result.out = read_file(out_path);
  result.err = read_file(err_path);
  std::filesystem::remove_all(dir);
  return result;
}

}  // namespace dsrl::testing
