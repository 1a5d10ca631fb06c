// Training-curve figures: the caption names only what the figure draws and how many states each
// rate was measured on.

#include "dsrl/experiment/plot/plot.h"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <string>

#include "dsrl/run/directory.h"
#include "dsrl/run/progress.h"
#include "support/scratch.h"

namespace dsrl::experiment {
namespace {

// A run directory with a config and a progress log of `rows` rows whose rate rises linearly.
void write_run(const std::string& path, std::uint64_t seed, int eval_points, int rows) {
  const run::RunDirectory dir(path);
  dir.create();
  run::RunConfig config;
  config.task = "dcmotor";
  config.deadline = 20;
  config.seed = seed;
  config.eval_points = eval_points;
  dir.write_config(config);
  run::ProgressWriter log = run::ProgressWriter::create(dir.progress_path(), run::common_progress_columns());
  for (int r = 0; r < rows; ++r)
    log.append({1000.0 * (r + 1), 1.0 * r, 1000.0, 10.0 * r, static_cast<double>(r) / rows, 0.0, 0.0});
}

std::string caption_of(const std::string& script) {
  const std::size_t begin = script.find("set multiplot");
  return script.substr(begin, script.find('\n', begin) - begin);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(PlotRuns, OneRunNamesNeitherBandNorFaintCurveAndSaysItsStates) {
  const std::string dir = testing::make_temp_dir();
  write_run(dir + "/a", 1, 20, 10);
  PlotOptions options;
  options.window = 1;
  const std::vector<std::string> figures = plot_runs({dir + "/a"}, options);
  ASSERT_EQ(figures.size(), 1u);
  const std::string script = read_text(dir + "/a/dcmotor-curves.gp");
  const std::string caption = caption_of(script);
  EXPECT_EQ(caption.find("band"), std::string::npos) << caption;
  EXPECT_EQ(caption.find("faint"), std::string::npos) << caption;
  EXPECT_NE(caption.find("each rate on 20 initial states"), std::string::npos) << caption;
  EXPECT_EQ(script.find("filledcurves"), std::string::npos);
}

TEST(PlotRuns, SeveralSeedsSmoothedNameTheBandTheFaintCurveAndEveryStateCount) {
  const std::string dir = testing::make_temp_dir();
  write_run(dir + "/runs/s1", 1, 20, 30);
  write_run(dir + "/runs/s2", 2, 50, 30);
  PlotOptions options;
  options.window = 5;
  options.out_dir = dir;
  plot_runs({dir}, options);
  const std::string script = read_text(dir + "/dcmotor-curves.gp");
  const std::string caption = caption_of(script);
  EXPECT_NE(caption.find("band: min-max over seeds"), std::string::npos) << caption;
  EXPECT_NE(caption.find("faint: unsmoothed mean"), std::string::npos) << caption;
  EXPECT_NE(caption.find("each rate on 20 or 50 initial states"), std::string::npos) << caption;
  EXPECT_NE(script.find("filledcurves"), std::string::npos);
}

}  // namespace
}  // namespace dsrl::experiment
