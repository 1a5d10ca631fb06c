#include "dsrl/core/text.h"

#include <fmt/format.h>

#include <charconv>

#include "dsrl/core/error.h"

namespace dsrl {

std::vector<std::string_view> split(std::string_view text, char separator) {
  std::vector<std::string_view> fields;
  std::size_t begin = 0;
  while (true) {
    const std::size_t end = text.find(separator, begin);
    fields.push_back(text.substr(begin, end == std::string_view::npos ? std::string_view::npos
                                                                      : end - begin));
    if (end == std::string_view::npos) return fields;
    begin = end + 1;
  }
}

std::vector<std::string> split_names(std::string_view text, char separator) {
  std::vector<std::string> out;
  for (const std::string_view field : split(text, separator))
    if (!field.empty()) out.emplace_back(field);
  return out;
}

std::vector<double> parse_number_list(std::string_view text, std::string_view what) {
  std::vector<double> values;
  for (std::string_view item : split(text)) {
    while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
    while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
    double value = 0.0;
    const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), value);
    require(!item.empty() && ec == std::errc() && ptr == item.data() + item.size(),
            "{}: '{}' is not a number", what, item);
    values.push_back(value);
  }
  return values;
}

std::string short_number(double value) { return fmt::format("{:.6g}", value); }

std::string vector_text(const Vector& x, std::string (*number)(double)) {
  std::string out = "[";
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    if (i > 0) out += ", ";
    out += number(x[i]);
  }
  return out + "]";
}

}  // namespace dsrl
