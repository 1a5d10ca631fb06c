#pragma once
// What the shield's sources share: a task's definition taken apart again, to build a variant of it
// (a conservative or a disturbed task) that differs in a few fields, and the number reader of
// their options.

#include <cmath>
#include <optional>
#include <string>

#include "dsrl/task/task.h"

namespace dsrl::shield::detail {

/// The finite number that is the whole of `text`, or none.
inline std::optional<double> finite_number(const std::string& text) {
  std::size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (used != text.size() || !std::isfinite(value)) return std::nullopt;
  return value;
}

inline task::TaskDefinition definition_of(const task::Task& task) {
  task::TaskDefinition d;
  d.name = task.name();
  d.description = task.description();
  d.plant = task.plant().clone();
  d.actions = task.actions();
  d.initial = task.initial();
  d.target = task.target();
  d.unsafe = task.unsafe();
  d.deadline = task.deadline();
  d.deadlines = task.deadlines();
  d.state_limit = task.state_limit();
  d.spec = task.spec_template();
  d.features = task.features();
  return d;
}

}  // namespace dsrl::shield::detail
