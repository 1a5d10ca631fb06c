#include "dsrl/spec/trace_csv.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>

#include "dsrl/core/archive.h"
#include "dsrl/core/error.h"
#include "dsrl/core/text.h"
#include "dsrl/spec/parser.h"

namespace dsrl::spec {

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> fields = dsrl::split(line);
  for (std::string_view& field : fields) field = trim(field);
  return fields;
}

std::string shown(std::string_view field) {
  std::string out;
  for (char c : field.substr(0, 40)) {
    const auto u = static_cast<unsigned char>(c);
    out += (u < 0x20 || u >= 0x7f) ? fmt::format("\\x{:02x}", u) : std::string(1, c);
  }
  return field.size() > 40 ? out + "..." : out;
}

}  // namespace

NamedTrace parse_trace_csv(std::string_view text, std::string_view source) {
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 byte order mark
  std::vector<std::string> names;
  std::vector<double> values;
  int line_number = 0;
  bool have_header = false;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t end = text.find('\n', pos);
    const std::string_view line =
        text.substr(pos, end == std::string_view::npos ? std::string_view::npos : end - pos);
    pos = end == std::string_view::npos ? text.size() : end + 1;
    ++line_number;
    if (trim(line).empty()) continue;
    const std::vector<std::string_view> fields = split(line);
    if (!have_header) {
      for (std::string_view f : fields) names.emplace_back(f);
      try {
        check_signal_names(names);
      } catch (const InvalidArgument& e) {
        throw ParseError(fmt::format("{} line {}: header: {}", source, line_number, e.what()),
                         line_number, 0);
      }
      have_header = true;
      continue;
    }
    if (fields.size() != names.size())
      throw ParseError(fmt::format("{} line {}: expected {} values (one per header column), found {}",
                                   source, line_number, names.size(), fields.size()),
                       line_number, 0);
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const std::string_view f = fields[i];
      double value = 0.0;
      const auto [ptr, ec] = std::from_chars(f.data(), f.data() + f.size(), value);
      if (f.empty() || ec != std::errc() || ptr != f.data() + f.size() || !std::isfinite(value))
        throw ParseError(fmt::format("{} line {}, column {} ({}): '{}' is not a finite number", source,
                                     line_number, i + 1, names[i], shown(f)),
                         line_number, static_cast<int>(i + 1));
      values.push_back(value);
    }
  }
  if (!have_header)
    throw ParseError(fmt::format("{} is empty: expected a header line naming the signals", source));
  if (values.empty())
    throw ParseError(fmt::format("{} has a header but no rows of samples", source), line_number, 0);
  return {names, Trace(static_cast<int>(names.size()), std::move(values))};
}

NamedTrace read_trace_csv(const std::string& path) {
  const std::string problem = input_file_problem(path, "trace file");
  require(problem.empty(), problem);
  return parse_trace_csv(read_text_file(path, "trace file"), path);
}

}  // namespace dsrl::spec
