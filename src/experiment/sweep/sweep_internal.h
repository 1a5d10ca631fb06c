#pragma once
// Helpers shared by the sweep's sources.

#include <string>

namespace dsrl::experiment::internal {

/// The last non-empty line of a text file ("" if there is none or it cannot be read).
std::string last_error_line(const std::string& path);

}  // namespace dsrl::experiment::internal
