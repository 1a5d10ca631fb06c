#pragma once
// A task's definition taken apart again, to build a variant of it (a conservative or a disturbed
// task) that differs in a few fields.

#include "dsrl/task/task.h"

namespace dsrl::shield::detail {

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
