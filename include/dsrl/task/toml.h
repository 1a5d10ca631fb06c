#pragma once
// The TOML task format of docs/TASKS.md (read and written back).

#include <string>
#include <string_view>

#include "dsrl/task/task.h"

namespace dsrl::task {

/// Parses a task file's text. `source` names it in messages.
/// @throws ParseError (with the line) on TOML syntax errors; InvalidArgument naming the field
/// (e.g. "target.radius must be > 0") on a missing, mistyped or inconsistent field.
Task task_from_toml(std::string_view text, std::string_view source = "task file");

/// Reads a task file. @throws InvalidArgument with input_file_problem's line ("task file 'x' does
/// not exist", "... is a directory", "...: permission denied") if it cannot be read; as
/// task_from_toml otherwise.
Task task_from_toml_file(const std::string& path);

/// The fully resolved task as TOML; task_from_toml(task_to_toml(t)) prints back the same text.
std::string task_to_toml(const Task& task);

}  // namespace dsrl::task
