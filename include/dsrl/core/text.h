#pragma once
// Small pieces of text every module writes or reads the same way: lists split at a separator,
// vectors written as "[a, b, c]".

#include <string>
#include <string_view>
#include <vector>

#include "dsrl/core/sets.h"

namespace dsrl {

/// The fields of `text` between the separators, as they are (no trimming): "a,,b" gives "a", "",
/// "b"; "" gives one empty field. The views point into `text`.
std::vector<std::string_view> split(std::string_view text, char separator = ',');

/// The fields of `text` that are not empty ("ds,,stl" gives "ds", "stl").
std::vector<std::string> split_names(std::string_view text, char separator = ',');

/// The numbers of a comma list "a, b, c" (spaces around a number are ignored), as a command-line
/// option gives them.
/// @throws InvalidArgument naming `what` and the item that is not a number.
std::vector<double> parse_number_list(std::string_view text, std::string_view what);

/// A number for people: 6 significant digits ("{:.6g}").
std::string short_number(double value);

/// "[a, b, c]", each entry written by `number` (short_number unless another is given).
std::string vector_text(const Vector& x, std::string (*number)(double) = short_number);

}  // namespace dsrl
