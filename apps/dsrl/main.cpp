// dsrl: deadline-safe reach-avoid control synthesis. The subcommands live in commands_*.cpp.

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <iostream>
#include <utility>
#include <vector>

#include "command.h"
#include "dsrl/core/error.h"

namespace dsrl::cli {

namespace {
std::vector<std::pair<int, AddCommands>>& registry() {
  static std::vector<std::pair<int, AddCommands>> groups;
  return groups;
}
}  // namespace

bool register_command_group(int order, AddCommands add) {
  registry().emplace_back(order, add);
  return true;
}

void print_json(const nlohmann::json& object) { std::cout << object.dump() << '\n' << std::flush; }

}  // namespace dsrl::cli

int main(int argc, char** argv) {
  CLI::App app{"dsrl: deadline-safe reach-avoid control synthesis with reinforcement learning"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "dsrl 0.1.0");
  auto groups = dsrl::cli::registry();
  std::stable_sort(groups.begin(), groups.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [order, add] : groups) add(app);
  if (argc > 1 && argv[1][0] != '-') {
    try {
      app.get_subcommand(argv[1]);
    } catch (const CLI::OptionNotFound&) {
      std::fprintf(stderr, "dsrl: error: unknown command '%s' (see dsrl --help)\n", argv[1]);
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "dsrl: error: %s (see dsrl --help)\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dsrl: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
