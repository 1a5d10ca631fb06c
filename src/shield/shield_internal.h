#pragma once
// What the shield's sources share: the number reader of their options.

#include <cmath>
#include <exception>
#include <optional>
#include <string>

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

}  // namespace dsrl::shield::detail
