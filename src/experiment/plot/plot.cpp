#include "dsrl/experiment/plot/plot.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "dsrl/core/archive.h"
#include "dsrl/core/error.h"
#include "dsrl/run/directory.h"
#include "dsrl/run/progress.h"

namespace dsrl::experiment {

namespace fs = std::filesystem;

namespace {

struct Curve {
  std::vector<double> steps;
  std::vector<double> ds;
  int eval_points = 0;  ///< initial states behind each rate
};

Curve read_curve(const run::RunDirectory& dir) {
  const run::ProgressTable table = run::read_progress(dir.progress_path());
  return Curve{table.column("step"), table.column("ds_rate")};
}

bool is_run(const std::string& dir) {
  const run::RunDirectory run(dir);
  return run.has_config() && fs::is_regular_file(run.progress_path());
}

std::vector<std::string> find_runs(const std::vector<std::string>& dirs) {
  std::vector<std::string> runs;
  auto add_children = [&](const fs::path& parent) {
    std::vector<std::string> found;
    for (const auto& entry : fs::directory_iterator(parent))
      if (entry.is_directory() && is_run(entry.path().string())) found.push_back(entry.path().string());
    std::sort(found.begin(), found.end());
    runs.insert(runs.end(), found.begin(), found.end());
  };
  for (const std::string& d : dirs) {
    const std::string problem = input_directory_problem(d, "plot: directory");
    require(problem.empty(), problem);
    if (is_run(d)) {
      runs.push_back(d);
    } else if (fs::is_directory(fs::path(d) / "runs")) {
      add_children(fs::path(d) / "runs");
    } else {
      add_children(d);
    }
  }
  return runs;
}

std::string colour(const std::string& reward) {
  // The paper's colours: deadline-safe orange, STL blue, distance green.
  if (reward.starts_with("ds")) return "#ff7f0e";
  if (reward == "stl") return "#1f77b4";
  if (reward == "distance") return "#2ca02c";
  if (reward == "pbrs") return "#9467bd";
  return "#7f7f7f";
}

std::string label(const std::string& reward) {
  if (reward == "ds") return "deadline-safe";
  if (reward == "stl") return "STL";
  if (reward == "distance") return "distance";
  return reward;
}

struct Band {
  std::vector<double> steps, raw, mean, lo, hi;
  int seeds = 0;
};

Band band(const std::vector<Curve>& curves, int half_width) {
  Band b;
  std::size_t rows = curves.front().steps.size();
  for (const Curve& c : curves) rows = std::min(rows, c.steps.size());
  std::vector<std::vector<double>> smooth;
  for (const Curve& c : curves) smooth.push_back(centred_mean(c.ds, half_width));
  b.seeds = static_cast<int>(curves.size());
  for (std::size_t i = 0; i < rows; ++i) {
    double sum = 0, raw = 0, lo = 1e300, hi = -1e300;
    for (std::size_t k = 0; k < smooth.size(); ++k) {
      sum += smooth[k][i];
      raw += curves[k].ds[i];
      lo = std::min(lo, smooth[k][i]);
      hi = std::max(hi, smooth[k][i]);
    }
    b.steps.push_back(curves.front().steps[i]);
    b.raw.push_back(raw / smooth.size());
    b.mean.push_back(sum / smooth.size());
    b.lo.push_back(lo);
    b.hi.push_back(hi);
  }
  return b;
}

// A task file is named by its file name, a built-in task by its name.
std::string display_name(const std::string& task) {
  return task.ends_with(".toml") ? fs::path(task).filename().string() : task;
}

// Literal text inside a double-quoted gnuplot string in enhanced mode (task files have '_').
std::string enhanced_literal(const std::string& text) {
  std::string out;
  for (char ch : text) {
    if (std::string_view("_^@&~{}").find(ch) != std::string_view::npos) out += "\\\\";
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  return out;
}

// "12k" for 12000, "500" for 500: the caption's window in steps.
std::string steps_text(double steps) {
  if (steps >= 1000) return fmt::format("{:.3g}k", steps / 1000);
  return fmt::format("{:.0f}", steps);
}

std::string safe_name(std::string s) {
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_') c = '_';
  return s;
}

}  // namespace

std::vector<double> centred_mean(const std::vector<double>& values, int half_width) {
  require(half_width >= 0, "centred mean: half width must be >= 0 (got {})", half_width);
  const std::size_t n = values.size(), h = static_cast<std::size_t>(half_width);
  std::vector<double> prefix(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + values[i];
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t lo = i >= h ? i - h : 0, hi = std::min(n, i + h + 1);
    out[i] = (prefix[hi] - prefix[lo]) / static_cast<double>(hi - lo);
  }
  return out;
}

std::vector<std::string> plot_runs(const std::vector<std::string>& dirs, const PlotOptions& options) {
  require(!options.window || *options.window >= 1, "plot: window must be >= 1 (got {})",
          options.window.value_or(0));
  const std::vector<std::string> runs = find_runs(dirs);
  require(!runs.empty(), "plot: no runs (directories that dsrl train wrote) found");
  const std::string out_dir = options.out_dir.empty() ? dirs.front() : options.out_dir;
  fs::create_directories(out_dir);

  // task -> deadline -> "reward (obs[, guided by ...])" -> curves over seeds
  std::map<std::string, std::map<int, std::map<std::pair<std::string, std::string>, std::vector<Curve>>>>
      groups;
  for (const std::string& dir : runs) {
    const run::RunDirectory run(dir);
    const run::RunConfig config = run.read_config();
    Curve c = read_curve(run);
    if (c.steps.empty()) continue;
    c.eval_points = config.eval_points;
    // Guided runs are their own curves beside the paper's method.
    const std::string setting =
        config.guide == "none" ? config.obs : config.obs + ", guided by " + config.guide;
    groups[config.task][config.deadline.value_or(0)][{config.reward, setting}].push_back(
        std::move(c));
  }
  std::vector<std::string> figures;
  for (const auto& [task, panels] : groups) {
    const std::string stem = fmt::format("{}/{}-curves", out_dir, safe_name(task));
    std::size_t rows = 0;
    double row_steps = 0;
    for (const auto& [deadline, lines] : panels)
      for (const auto& [key, curves] : lines)
        for (const Curve& c : curves) {
          rows = std::max(rows, c.steps.size());
          if (c.steps.size() >= 2) row_steps = std::max(row_steps, c.steps[1] - c.steps[0]);
        }
    const int window =
        options.window ? *options.window : std::max(1, static_cast<int>(rows / 25));
    const int half_width = window / 2;
    std::ofstream dat(stem + ".dat", std::ios::trunc);
    std::ostringstream gp;
    const int width = std::max(760, 520 * static_cast<int>(panels.size()));
    const std::string smoothing =
        half_width == 0 ? std::string("unsmoothed")
                        : fmt::format("centred mean over {} rows ({} steps)", 2 * half_width + 1,
                                      steps_text((2 * half_width + 1) * row_steps));
    // The caption names only what the figure draws: a band needs two seeds of one line, the faint
    // curve a window wider than one row.
    bool any_band = false;
    std::set<int> eval_points;
    for (const auto& [deadline, lines] : panels)
      for (const auto& [key, curves] : lines) {
        any_band = any_band || curves.size() >= 2;
        for (const Curve& c : curves) eval_points.insert(c.eval_points);
      }
    std::string caption = smoothing;
    if (any_band) caption += "; band: min-max over seeds";
    if (half_width > 0) caption += "; faint: unsmoothed mean";
    caption += fmt::format("; each rate on {} initial state{}", fmt::join(eval_points, " or "),
                           eval_points.size() == 1 && *eval_points.begin() == 1 ? "" : "s");
    gp << fmt::format("set terminal pngcairo size {},500 enhanced font 'Sans,11'\n", width)
       << fmt::format("set output '{}.png'\n", stem)
       << fmt::format("set multiplot layout 1,{} title \"{}{}: deadline-safe rate during training"
                      "\\n{{/*0.8 {}}}\"\n",
                      panels.size(), enhanced_literal(options.title_prefix),
                      enhanced_literal(display_name(task)), caption)
       << "set yrange [0:1]\nset grid\nset key outside below horizontal noopaque nobox\n"
       << "set xlabel 'training steps'\n"
       << "set ylabel 'deadline-safe rate'\nset format x '%.0s%c'\n"
       << "set style fill transparent solid 0.2 noborder\n";
    int block = 0;
    for (const auto& [deadline, lines] : panels) {
      std::vector<std::string> plots;
      for (const auto& [key, curves] : lines) {
        const Band b = band(curves, half_width);
        dat << fmt::format("# {} T={} {} ({}) seeds={}: step smoothed-mean min max raw-mean\n",
                           task, deadline, key.first, key.second, b.seeds);
        for (std::size_t i = 0; i < b.steps.size(); ++i)
          dat << fmt::format("{} {:.6f} {:.6f} {:.6f} {:.6f}\n", b.steps[i], b.mean[i], b.lo[i],
                             b.hi[i], b.raw[i]);
        dat << "\n\n";
        // Guided curves in a darker red than the paper's orange.
        const std::string c =
            key.second.find(", guided") == std::string::npos ? colour(key.first) : "#d62728";
        if (b.seeds >= 2)
          plots.push_back(fmt::format("'{}.dat' index {} using 1:3:4 with filledcurves lc rgb '{}' "
                                      "notitle",
                                      stem, block, c));
        // #AARRGGBB: alpha 0xa0 of 0xff transparent, so the raw curve stays behind the smoothed one.
        if (half_width > 0)
          plots.push_back(fmt::format("'{}.dat' index {} using 1:5 with lines lw 1 lc rgb '#a0{}' "
                                      "notitle",
                                      stem, block, c.substr(1)));
        plots.push_back(fmt::format("'{}.dat' index {} using 1:2 with lines lw 2 lc rgb '{}' "
                                    "title '{} ({}, {} seed{})'",
                                    stem, block, c, label(key.first), key.second, b.seeds,
                                    b.seeds == 1 ? "" : "s"));
        ++block;
      }
      gp << fmt::format("set title 'T = {}'\n", deadline) << "plot "
         << fmt::format("{}", fmt::join(plots, ", \\\n     ")) << '\n';
    }
    gp << "unset multiplot\n";
    {
      std::ofstream script(stem + ".gp", std::ios::trunc);
      script << gp.str();
    }
    dat.close();
    const std::string command = fmt::format("gnuplot '{}.gp' 2> '{}.gnuplot.log'", stem, stem);
    if (std::system(command.c_str()) != 0)
      throw Error(fmt::format("plot: gnuplot failed on {}.gp (see {}.gnuplot.log)", stem, stem));
    figures.push_back(stem + ".png");
  }
  return figures;
}

std::vector<std::string> plot_pac(const std::string& out_dir, const std::vector<std::string>& run_dirs,
                                  double p_star_lo, double epsilon_ds, std::int64_t episodes) {
  require(!run_dirs.empty(), "plot_pac: no runs");
  const fs::path dir(out_dir);
  std::vector<double> ep;
  std::vector<std::vector<double>> ds, to_reach;  // [row][run]
  for (const std::string& run_dir : run_dirs) {
    const run::ProgressTable table = run::read_progress(run::RunDirectory(run_dir).progress_path());
    const auto e = table.column("episodes"), d = table.column("ds_rate"),
               r = table.column("eval_return_to_reach");
    if (ep.empty()) {
      ep = e;
      ds.resize(e.size());
      to_reach.resize(e.size());
    }
    require(e == ep, "plot_pac: the runs in {} and {} were evaluated at different episodes",
            run_dirs.front(), run_dir);
    for (std::size_t i = 0; i < e.size(); ++i) {
      ds[i].push_back(d[i]);
      to_reach[i].push_back(r[i]);
    }
  }
  auto mean_min_max = [](const std::vector<double>& x) {
    double sum = 0.0;
    for (double v : x) sum += v;
    return fmt::format("{} {} {}", sum / static_cast<double>(x.size()),
                       *std::min_element(x.begin(), x.end()), *std::max_element(x.begin(), x.end()));
  };
  std::string data =
      "# episodes ds_rate(mean min max) eval_return_to_reach(mean min max) over the runs\n";
  for (std::size_t i = 0; i < ep.size(); ++i)
    data += fmt::format("{} {} {}\n", ep[i], mean_min_max(ds[i]), mean_min_max(to_reach[i]));
  write_file_atomically((dir / "pac.dat").string(), data);
  const std::string script = fmt::format(
      R"GP(# Figs. 7 and 8 of the paper from the runs' progress logs (dsrl reproduce pac).
set terminal pngcairo size 800,500 font ',11' noenhanced
set grid
set key bottom right
set xrange [0:{episodes}]
set xlabel 'training episodes'

set output 'fig7_cumulative_reward.png'
set title "DGPQ (ds-pac): test reward summed until the first reach\n(an episode that never reaches sums to exactly R_fail)"
set ylabel 'mean over the test points'
plot 'pac.dat' using 1:6:7 with filledcurves fs transparent solid 0.2 noborder title 'min-max over {runs} seed(s)', \
     'pac.dat' using 1:5 with linespoints lw 2 pt 7 title 'greedy policy (mean)'

set output 'fig8_ds_rate.png'
set title 'DGPQ (ds-pac): deadline-safe rate on the test points'
set ylabel 'deadline-safe rate'
set yrange [0:1.05]
plot 'pac.dat' using 1:3:4 with filledcurves fs transparent solid 0.2 noborder title 'min-max over {runs} seed(s)', \
     'pac.dat' using 1:2 with linespoints lw 2 pt 7 title 'greedy policy (mean)', \
     {p} with lines dt 2 lw 2 title sprintf('witness lower bound on P* (%.2f)', {p}), \
     {q} with lines dt 3 lw 2 title sprintf('P*_lo - eps_ds (%.2f)', {q})
)GP",
      fmt::arg("episodes", episodes), fmt::arg("p", p_star_lo), fmt::arg("q", p_star_lo - epsilon_ds),
      fmt::arg("runs", run_dirs.size()));
  write_file_atomically((dir / "pac.gp").string(), script);
  const std::string command =
      fmt::format("cd '{}' && gnuplot pac.gp > gnuplot.log 2>&1", dir.string());
  if (std::system(command.c_str()) != 0) return {};
  return {"fig7_cumulative_reward.png", "fig8_ds_rate.png"};
}

}  // namespace dsrl::experiment
