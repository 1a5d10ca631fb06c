#pragma once
// The tasks the shield benchmarks time: the DC motor, the attitude task and every example task
// file with continuous actions (the shield's scope), examples in name order.

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "dsrl/task/registry.h"

inline const std::vector<std::string>& shield_bench_tasks() {
  static const std::vector<std::string> tasks = [] {
    std::vector<std::string> files;
    for (const auto& entry :
         std::filesystem::directory_iterator(std::string(DSRL_SOURCE_DIR) + "/docs/examples"))
      if (entry.path().extension() == ".toml") files.push_back(entry.path().string());
    std::sort(files.begin(), files.end());
    std::vector<std::string> out = {"dcmotor", "attitude"};
    for (const std::string& file : files)
      if (!dsrl::task::load_task(file).actions().is_discrete()) out.push_back(file);
    return out;
  }();
  return tasks;
}

inline int shield_bench_task_count() { return static_cast<int>(shield_bench_tasks().size()); }
