#pragma once
// The progress log of a run (progress.csv): one row per evaluation during training. The first
// columns are the same for every learner:
//   step          environment steps so far
//   wall_s        wall-clock seconds since the run started (a resume adds on)
//   steps_per_s   steps per second since the previous row
//   episodes      training episodes finished
//   ds_rate       deadline-safe rate of the deterministic policy on the evaluation states
//   eval_return   its mean undiscounted return
//   eval_return_to_reach   its mean return up to and including the first reach (paper Fig. 7)
// then the learner's own metrics (SAC: train_return, losses, ent_coef, updates; DGPQ:
// delayed_updates, envelope_points). wall_s and steps_per_s are timings; every other column
// depends only on the configuration and the seed.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace dsrl::run {

/// The columns every progress log starts with.
const std::vector<std::string>& common_progress_columns();
/// Columns that are timings (left out when two logs are compared for equality).
bool is_timing_column(std::string_view name);

/// Appends rows to a progress log; one writer per file. Every row rewrites the file through a
/// temporary and a rename, so a reader never sees half a row.
class ProgressWriter {
 public:
  /// Starts a new log at `path` with these columns (replacing any file there).
  /// @throws Error if it cannot be written.
  static ProgressWriter create(const std::string& path, std::vector<std::string> columns);
  /// Continues the log at `path`: checks that its columns are `columns` and drops the rows after
  /// step `last_step` (written after the checkpoint that is being resumed).
  /// @throws Error if the file is missing, has other columns or cannot be rewritten.
  static ProgressWriter resume(const std::string& path, std::vector<std::string> columns,
                               std::int64_t last_step);

  const std::vector<std::string>& columns() const { return columns_; }
  /// Writes one row (one value per column).
  /// @throws InvalidArgument if the count is wrong; Error if writing fails.
  void append(const std::vector<double>& values);

 private:
  ProgressWriter(std::string path, std::vector<std::string> columns, std::string text);
  std::string path_;
  std::vector<std::string> columns_;
  std::string text_;  ///< the whole file
};

/// A progress log as read back: columns and rows of numbers (NaN where a mean had nothing).
struct ProgressTable {
  std::string source;
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;

  /// Index of a column. @throws Error naming the file if there is no such column.
  std::size_t column_index(std::string_view name) const;
  bool has_column(std::string_view name) const;
  /// One column, top to bottom.
  std::vector<double> column(std::string_view name) const;
};

/// Reads a progress log. @throws Error if it cannot be read; ParseError naming the file and line
/// if a row has the wrong number of fields or a field is not a number.
ProgressTable read_progress(const std::string& path);
/// The same from text (`source` names it in messages).
ProgressTable parse_progress(std::string_view text, const std::string& source);

}  // namespace dsrl::run
