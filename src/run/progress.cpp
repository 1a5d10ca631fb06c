#include "dsrl/run/progress.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

#include "dsrl/core/archive.h"
#include "dsrl/core/error.h"
#include "dsrl/core/text.h"

namespace dsrl::run {

namespace {

// Counts print as whole numbers; other values with 9 significant digits (which is the same text for
// whole numbers below 1e9).
std::string number_text(double v) {
  if (std::isnan(v)) return "nan";
  if (v == std::floor(v) && std::abs(v) < 0x1p53) return fmt::format("{}", static_cast<std::int64_t>(v));
  return fmt::format("{:.9g}", v);
}

double parse_number(std::string_view text, const std::string& source, std::size_t line) {
  if (text == "nan") return std::numeric_limits<double>::quiet_NaN();
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size())
    throw ParseError(fmt::format("{}:{}: '{}' is not a number", source, line, text),
                     static_cast<int>(line));
  return v;
}

}  // namespace

const std::vector<std::string>& common_progress_columns() {
  static const std::vector<std::string> columns = {
      "step", "wall_s", "steps_per_s", "episodes", "ds_rate", "eval_return",
      "eval_return_to_reach"};
  return columns;
}

bool is_timing_column(std::string_view name) { return name == "wall_s" || name == "steps_per_s"; }

ProgressWriter::ProgressWriter(std::string path, std::vector<std::string> columns, std::string text)
    : path_(std::move(path)), columns_(std::move(columns)), text_(std::move(text)) {}

ProgressWriter ProgressWriter::create(const std::string& path, std::vector<std::string> columns) {
  std::string text = fmt::format("{}\n", fmt::join(columns, ","));
  write_file_atomically(path, text);
  return ProgressWriter(path, std::move(columns), std::move(text));
}

ProgressWriter ProgressWriter::resume(const std::string& path, std::vector<std::string> columns,
                                      std::int64_t last_step) {
  const ProgressTable table = read_progress(path);
  if (table.columns != columns)
    throw Error(fmt::format("{}: its columns ({}) are not this run's ({})", path,
                            fmt::join(table.columns, ","), fmt::join(columns, ",")));
  // Rows after the checkpoint were written before the interruption: the resumed run writes them
  // again. The kept lines are copied as they are, so the file stays byte for byte what it was.
  const std::string text = read_text_file(path);
  std::string kept;
  std::size_t start = 0;
  bool header = true;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string_view line(text.data() + start, end - start);
    if (header || (!line.empty() && parse_number(split(line).front(), path, 0) <=
                                        static_cast<double>(last_step)))
      kept.append(line).push_back('\n');
    header = false;
    start = end + 1;
  }
  write_file_atomically(path, kept);
  return ProgressWriter(path, std::move(columns), std::move(kept));
}

void ProgressWriter::append(const std::vector<double>& values) {
  require(values.size() == columns_.size(), "progress: {} values for {} columns", values.size(),
          columns_.size());
  std::string row;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) row.push_back(',');
    const std::string& name = columns_[i];
    if (name == "wall_s") {
      row += fmt::format("{:.3f}", values[i]);
    } else if (name == "steps_per_s") {
      row += fmt::format("{:.1f}", values[i]);
    } else {
      row += number_text(values[i]);
    }
  }
  row.push_back('\n');
  text_ += row;
  write_file_atomically(path_, text_);
}

std::size_t ProgressTable::column_index(std::string_view name) const {
  const auto it = std::find(columns.begin(), columns.end(), name);
  if (it == columns.end()) throw Error(fmt::format("{}: no '{}' column", source, name));
  return static_cast<std::size_t>(it - columns.begin());
}

bool ProgressTable::has_column(std::string_view name) const {
  return std::find(columns.begin(), columns.end(), name) != columns.end();
}

std::vector<double> ProgressTable::column(std::string_view name) const {
  const std::size_t k = column_index(name);
  std::vector<double> out;
  out.reserve(rows.size());
  for (const auto& row : rows) out.push_back(row[k]);
  return out;
}

ProgressTable parse_progress(std::string_view text, const std::string& source) {
  ProgressTable table;
  table.source = source;
  std::size_t start = 0, line_number = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(start, end - start);
    start = end + 1;
    ++line_number;
    if (line.empty()) continue;
    const std::vector<std::string_view> fields = split(line);
    if (table.columns.empty()) {
      for (const std::string_view f : fields)
        if (f.empty()) throw ParseError(fmt::format("{}:1: an empty column name", source), 1);
      table.columns.assign(fields.begin(), fields.end());
      continue;
    }
    if (fields.size() != table.columns.size())
      throw ParseError(fmt::format("{}:{}: {} fields, the header has {}", source, line_number,
                                   fields.size(), table.columns.size()),
                       static_cast<int>(line_number));
    std::vector<double> row;
    row.reserve(fields.size());
    for (const std::string_view f : fields) row.push_back(parse_number(f, source, line_number));
    table.rows.push_back(std::move(row));
  }
  if (table.columns.empty()) throw ParseError(fmt::format("{}: empty progress log", source));
  return table;
}

ProgressTable read_progress(const std::string& path) {
  return parse_progress(read_text_file(path), path);
}

}  // namespace dsrl::run
