#pragma once
// Training curves like the paper's Figs. 4-6: deadline-safe rate over training steps, smoothed with
// a centred window, one line per reward (mean over seeds) drawn over the faint unsmoothed mean, with
// the spread over seeds shaded, one panel per deadline, one figure per task. Rendered by gnuplot
// from data files and a script written beside the PNG (so a figure can be restyled by hand).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace dsrl::experiment {

struct PlotOptions {
  std::string out_dir;  ///< where <task>-curves.{png,gp} and the .dat files go
  /// Smoothing window in progress.csv rows, centred (an even number is rounded up to odd); by
  /// default about 1/25 of the rows. The caption states it in steps.
  std::optional<int> window;
  std::string title_prefix;
};

/// Plots the runs in `dirs`; a directory with a runs/ subdirectory (a reproduce output) stands for
/// every run in it. Returns the PNG paths.
/// @throws InvalidArgument if no run is found or window < 1; dsrl::Error if gnuplot fails.
std::vector<std::string> plot_runs(const std::vector<std::string>& dirs, const PlotOptions& options);

/// Centred moving average: out[i] is the mean of values[i - h .. i + h], the window clipped to the
/// series at both ends. Centred, so a rise or a fall stays where it happened (a trailing window
/// moves it later by half the window). @throws InvalidArgument if half_width < 0.
std::vector<double> centred_mean(const std::vector<double>& values, int half_width);

/// The paper's Figs. 7 and 8 (dsrl reproduce pac) from the DGPQ runs in `run_dirs` (one per
/// seed, all with the same evaluation schedule): cumulative test reward and deadline-safe rate over
/// training episodes, the mean over the runs with their min-max band, and the witness lower bound
/// on P* and P*_lo - eps_ds drawn in. Writes OUT/pac.dat and OUT/pac.gp and runs gnuplot in OUT;
/// returns the PNG names written, or none if gnuplot failed (its output is in OUT/gnuplot.log).
/// @throws dsrl::Error if a progress log cannot be read or the files cannot be written.
/// @throws InvalidArgument if run_dirs is empty or the runs' schedules differ.
std::vector<std::string> plot_pac(const std::string& out_dir, const std::vector<std::string>& run_dirs,
                                  double p_star_lo, double epsilon_ds, std::int64_t episodes);

}  // namespace dsrl::experiment
