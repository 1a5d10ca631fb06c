#pragma once
// Recorded traces as CSV: a header line naming the signals, then one line of numbers per time
// step, comma-separated (spaces around fields and blank lines are ignored; no quoting).

#include <string>
#include <string_view>
#include <vector>

#include "dsrl/spec/evaluate.h"

namespace dsrl::spec {

struct NamedTrace {
  std::vector<std::string> names;  // column i of `trace` is signal names[i]
  Trace trace;
};

/// Reads CSV text; `source` names it in messages ("run.csv line 4: ...").
/// @throws ParseError (with line and 1-based field number as column) on an empty text, a header
///   name that is not a valid signal name, a row with the wrong number of fields, a field that
///   is not a finite number, or no data rows.
NamedTrace parse_trace_csv(std::string_view text, std::string_view source = "trace");

/// Reads the file at `path`. @throws InvalidArgument with input_file_problem's line ("trace file
/// 'x' does not exist", ...) if it cannot be read; ParseError as above.
NamedTrace read_trace_csv(const std::string& path);

}  // namespace dsrl::spec
