// Trajectory pictures: the sets' shapes on a plane and their bands along one coordinate, worked by
// hand, and the figures gnuplot draws from a trajectories file.

#include "dsrl/experiment/plot/trajectory_plot.h"
#include "dsrl/plant/plant.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <numbers>

#include <fstream>
#include <iterator>

#include <filesystem>
#include <limits>

#include "dsrl/core/error.h"
#include "dsrl/env/trajectory_csv.h"
#include "dsrl/task/toml.h"
#include "support/planar_task.h"
#include "support/scratch.h"

namespace dsrl::experiment {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(ClipHalfPlane, KeepsThePartWhereTheInequalityHolds) {
  const PlotRect view{0, 2, 0, 2};
  // x <= 1: the left half, counter-clockwise from the origin.
  EXPECT_EQ(clip_half_plane(view, 1, 0, 1), (std::vector<Point2>{{0, 0}, {1, 0}, {1, 2}, {0, 2}}));
  // x + y <= 1: the triangle at the origin.
  EXPECT_EQ(clip_half_plane(view, 1, 1, 1), (std::vector<Point2>{{0, 0}, {1, 0}, {0, 1}}));
  // x <= -1 misses the view; x <= 5 holds all of it.
  EXPECT_TRUE(clip_half_plane(view, 1, 0, -1).empty());
  EXPECT_EQ(clip_half_plane(view, 1, 0, 5).size(), 4u);
}

TEST(CoordinateBands, AreTheExtentOfEachMember) {
  const Region ball(Ball(make_vector({1, 2}), 0.5));
  using Band = std::array<double, 2>;
  EXPECT_EQ(coordinate_bands(ball, 1), (std::vector<Band>{{1.5, 2.5}}));
  // x1 >= 1.6, any x2: a band along x1, none along x2 (it spans the axis).
  const Region wall(Box::with_infinite_bounds(make_vector({1.6, -kInf}), make_vector({kInf, kInf})));
  EXPECT_EQ(coordinate_bands(wall, 0), (std::vector<Band>{{1.6, kInf}}));
  EXPECT_TRUE(coordinate_bands(wall, 1).empty());
  const Region both = Region::union_of({ball, wall});
  EXPECT_EQ(coordinate_bands(both, 0), (std::vector<Band>{{0.5, 1.5}, {1.6, kInf}}));
  EXPECT_THROW(coordinate_bands(ball, 2), InvalidArgument);
}

TEST(PlaneShapes, BallsAreDiscsBoxesAndHalfPlanesAreClippedPolygons) {
  const PlotRect view{-2, 2, -2, 2};
  const std::vector<PlaneShape> disc = plane_shapes(Region(Ball(make_vector({0, 1, 0}), 0.5)), 0, 1, view);
  ASSERT_EQ(disc.size(), 1u);
  EXPECT_EQ(disc[0].kind, PlaneShape::Kind::ellipse);
  EXPECT_EQ(disc[0].center, (Point2{0, 1}));
  EXPECT_EQ(disc[0].width, 1.0);
  const std::vector<PlaneShape> wall =
      plane_shapes(Region(Box::with_infinite_bounds(make_vector({1, -kInf, 0}), make_vector({kInf, kInf, 1}))), 0, 1, view);
  ASSERT_EQ(wall.size(), 1u);
  EXPECT_EQ(wall[0].vertices, (std::vector<Point2>{{1, -2}, {2, -2}, {2, 2}, {1, 2}}));
  // A half-space in x3 projects onto the whole (x1, x2) plane: not drawn, and said so.
  bool not_drawn = false;
  EXPECT_TRUE(plane_shapes(Region(HalfSpace(make_vector({0, 0, 1}), 0)), 0, 1, view, &not_drawn).empty());
  EXPECT_TRUE(not_drawn);
  EXPECT_TRUE(plane_shapes(Region(Ball(make_vector({5, 5, 0}), 0.5)), 0, 1, view).empty());  // outside
}

TEST(PlaneShapes, TheNewSetKindsAreDrawnWhereThePlaneDecidesThem) {
  const PlotRect view{-2, 2, -2, 2};
  // A disc over (x1, x2) of a three-state task; over x1 alone a strip; over x3 not drawn.
  const std::vector<PlaneShape> disc = plane_shapes(Region(CoordinateBall({0, 1}, make_vector({0, 1}), 0.5, 3)), 0, 1, view);
  ASSERT_EQ(disc.size(), 1u);
  EXPECT_EQ(disc[0].kind, PlaneShape::Kind::ellipse);
  EXPECT_EQ(disc[0].center, (Point2{0, 1}));
  const std::vector<PlaneShape> strip = plane_shapes(Region(CoordinateBall({0}, make_vector({1}), 0.5, 3)), 0, 1, view);
  ASSERT_EQ(strip.size(), 1u);
  EXPECT_EQ(strip[0].vertices, (std::vector<Point2>{{0.5, -2}, {1.5, -2}, {1.5, 2}, {0.5, 2}}));
  bool not_drawn = false;
  EXPECT_TRUE(plane_shapes(Region(CoordinateBall({2}, make_vector({1}), 0.5, 3)), 0, 1, view, &not_drawn).empty());
  EXPECT_TRUE(not_drawn);
  // The triangle x1 >= 0, x2 >= 0, x1 + x2 <= 1.
  const Matrix A = (Matrix(3, 3) << -1, 0, 0, 0, -1, 0, 1, 1, 0).finished();
  const std::vector<PlaneShape> triangle = plane_shapes(Region(Polytope(A, make_vector({0, 0, 1}))), 0, 1, view);
  ASSERT_EQ(triangle.size(), 1u);
  ASSERT_EQ(triangle[0].vertices.size(), 3u);
  for (const Point2& p : triangle[0].vertices) {
    EXPECT_GE(p[0], -1e-12);
    EXPECT_GE(p[1], -1e-12);
    EXPECT_LE(p[0] + p[1], 1 + 1e-12);
  }
  not_drawn = false;
  const Matrix B = (Matrix(1, 3) << 1, 0, 1).finished();
  EXPECT_TRUE(plane_shapes(Region(Polytope(B, make_vector({0}))), 0, 1, view, &not_drawn).empty());
  EXPECT_TRUE(not_drawn);
  // An expression of x1, x2: cells whose centres are inside, each inside the disc's bounding box.
  const Region round(ExpressionSet(plant::parse_state_predicate("x1^2 + x2^2 - 1", 3, "expr")));
  const std::vector<PlaneShape> cells = plane_shapes(round, 0, 1, view);
  ASSERT_FALSE(cells.empty());
  double area = 0;
  for (const PlaneShape& c : cells) {
    EXPECT_FALSE(c.outline);
    area += (c.vertices[1][0] - c.vertices[0][0]) * (c.vertices[2][1] - c.vertices[1][1]);
  }
  EXPECT_NEAR(area, std::numbers::pi, 0.05);  // the unit disc, sampled on a 200 x 200 grid of 4 x 4
  not_drawn = false;
  EXPECT_TRUE(plane_shapes(Region(ExpressionSet(plant::parse_state_predicate("x3 - 1", 3, "expr"))), 0, 1, view,
                           &not_drawn)
                  .empty());
  EXPECT_TRUE(not_drawn);
}

TEST(DecidedBy, TheNewSetKinds) {
  const std::array<int, 1> x1{0};
  const std::array<int, 2> x1x2{0, 1};
  const Region disc(CoordinateBall({1, 0}, make_vector({0, 0}), 1, 3));
  EXPECT_FALSE(decided_by(disc, x1));
  EXPECT_TRUE(decided_by(disc, x1x2));
  const Region slab(Polytope((Matrix(2, 3) << 1, 0, 0, -1, 0, 0).finished(), make_vector({1, 1})));
  EXPECT_TRUE(decided_by(slab, x1));
  const Region tilted(Polytope((Matrix(1, 3) << 1, 0, 1).finished(), make_vector({1})));
  EXPECT_FALSE(decided_by(tilted, x1x2));
  const Region of_x2(ExpressionSet(plant::parse_state_predicate("abs(x2) - 1", 3, "expr")));
  EXPECT_FALSE(decided_by(of_x2, x1));
  EXPECT_TRUE(decided_by(of_x2, x1x2));
}

TEST(DecidedBy, OnlyWhenNoOtherCoordinateMatters) {
  const std::array<int, 1> x1{0};
  const std::array<int, 2> x1x2{0, 1};
  struct Case {
    Region member;
    bool by_x1, by_x1x2;
  };
  const std::vector<Case> cases = {
      // A ball over (x1, x2, x3) needs all three; over (x1, x2) the plane decides it.
      {Region(Ball(make_vector({0, 0, 0}), 1)), false, false},
      {Region(Ball(make_vector({0, 0}), 1)), false, true},
      // x1 >= 1.6, any x2, x3: a slab of x1.
      {Region(Box::with_infinite_bounds(make_vector({1.6, -kInf, -kInf}), make_vector({kInf, kInf, kInf}))), true, true},
      // x1 >= 1.5 and x2 <= -1: a quadrant, decided by the plane, not by x1.
      {Region(Box::with_infinite_bounds(make_vector({1.5, -kInf, -kInf}), make_vector({kInf, -1, kInf}))), false, true},
      {Region(Box(make_vector({0, 0, 0}), make_vector({1, 1, 1}))), false, false},
      {Region(HalfSpace(make_vector({2, 0, 0}), 1)), true, true},
      {Region(HalfSpace(make_vector({1, 1, 0}), 1)), false, true},
      {Region(HalfSpace(make_vector({0, 0, 1}), 1)), false, false},
  };
  for (std::size_t k = 0; k < cases.size(); ++k) {
    EXPECT_EQ(decided_by(cases[k].member, x1), cases[k].by_x1) << k;
    EXPECT_EQ(decided_by(cases[k].member, x1x2), cases[k].by_x1x2) << k;
  }
  EXPECT_THROW(decided_by(Region::union_of({cases[0].member, cases[4].member}), x1), InvalidArgument);
  const std::array<int, 1> x4{3};
  EXPECT_THROW(decided_by(cases[0].member, x4), InvalidArgument);
}

// The planar task with a target ball at (3, 0).
std::string planar_toml() {
  return testing::planar_task_head(3) + "[target]\ncenter = [3, 0]\nradius = 0.5\n";
}

TEST(PlotTrajectories, DrawsStatesAndPhaseAndChecksTheDimensions) {
  const task::Task task = task::task_from_toml(planar_toml() + R"([[unsafe]]
low = [1.5, -inf]
high = [inf, -1]
)");
  env::Trajectory t;
  t.states = {make_vector({0, 0}), make_vector({1, 0}), make_vector({2, 0}), make_vector({3, 0})};
  t.actions = {make_vector({1, 0}), make_vector({1, 0}), make_vector({1, 0})};
  t.rewards = {0.0, 0.0, 10.0};
  t.marks = {env::StateMarks{}, env::StateMarks{}, env::StateMarks{}, env::StateMarks{true, false, false}};
  const std::string dir = testing::make_temp_dir();
  const std::vector<int> labels = {7};
  env::write_trajectories_csv_file(dir + "/t.csv", task, std::span<const env::Trajectory>(&t, 1), labels);
  const TrajectoryPlot plot = plot_trajectories(dir + "/t.csv");
  ASSERT_EQ(plot.figures, (std::vector<std::string>{dir + "/t-states.png", dir + "/t-phase.png"}));
  for (const std::string& f : plot.figures) EXPECT_GT(std::filesystem::file_size(f), 1000u) << f;
  EXPECT_TRUE(plot.notes.empty());
  TrajectoryPlotOptions same;
  same.dims = std::array<int, 2>{2, 2};
  EXPECT_THROW(plot_trajectories(dir + "/t.csv", same), InvalidArgument);
  TrajectoryPlotOptions out_of_range;
  out_of_range.dims = std::array<int, 2>{1, 3};
  EXPECT_THROW(plot_trajectories(dir + "/t.csv", out_of_range), InvalidArgument);
}

TEST(PlotTrajectories, NamesTheStateLimitOnlyWhereItIsDrawn) {
  // The view spans the data and the sets (about [-0.5, 3.5] x [-0.5, 0.5] here, padded): a limit
  // at +-100 lies outside every panel, one at x1 <= 3.2 inside the first.
  for (const auto& [limit, drawn] : {std::pair{"low = [-100, -100]\nhigh = [100, 100]", false},
                                     std::pair{"low = [-100, -100]\nhigh = [3.2, 100]", true}}) {
    const task::Task task = task::task_from_toml(planar_toml() + "[limits]\n" + limit + "\n");
    env::Trajectory t;
    t.states = {make_vector({0, 0}), make_vector({1, 0}), make_vector({2, 0})};
    t.actions = {make_vector({1, 0}), make_vector({1, 0})};
    t.rewards = {0.0, 0.0};
    t.marks = {env::StateMarks{}, env::StateMarks{}, env::StateMarks{}};
    const std::string dir = testing::make_temp_dir();
    const std::vector<int> labels = {1};
    env::write_trajectories_csv_file(dir + "/t.csv", task, std::span<const env::Trajectory>(&t, 1), labels);
    plot_trajectories(dir + "/t.csv");
    std::ifstream in(dir + "/t-trajectories.gp");
    const std::string script((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(script.find("title 'state limit'") != std::string::npos, drawn) << limit;
  }
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Straight lines from (0, y0) along x1, `steps` long, with their marks as the environment sets them.
std::vector<env::Trajectory> lines_along_x1(const std::vector<double>& y0, int steps, bool mark_unsafe) {
  std::vector<env::Trajectory> out;
  for (double y : y0) {
    env::Trajectory t;
    for (int k = 0; k <= steps; ++k) {
      t.states.push_back(make_vector({0.5 * k, y}));
      t.marks.push_back(env::StateMarks{false, mark_unsafe && k == steps, false});
      if (k > 0) {
        t.actions.push_back(make_vector({1, 0}));
        t.rewards.push_back(0.0);
      }
    }
    out.push_back(std::move(t));
  }
  return out;
}

// The legend is the text after the last "plot NaN notitle" of each figure's part of the script.
std::string legend_of(const std::string& script, const std::string& figure) {
  const std::size_t begin = script.find(figure);
  const std::size_t end = script.find("unset multiplot", begin);
  const std::size_t key = script.rfind("plot NaN notitle", end);
  EXPECT_NE(begin, std::string::npos) << figure;
  EXPECT_GT(key, begin) << figure;
  return script.substr(key, end - key);
}

TEST(PlotTrajectories, TheLegendListsEveryTrajectorySetAndMarkerDrawn) {
  // A ball target: along x1 alone only its projection is drawn, on the (x1, x2) plane the disc
  // itself. The unsafe slab x2 <= -1 is decided by x2 alone.
  const task::Task task = task::task_from_toml(planar_toml() + R"([[unsafe]]
low = [-inf, -inf]
high = [inf, -1]
)");
  const std::vector<env::Trajectory> six = lines_along_x1({-0.5, -0.3, -0.1, 0.1, 0.3, 0.5}, 6, false);
  const std::vector<int> labels = {0, 1, 2, 3, 4, 5};
  const std::string dir = testing::make_temp_dir();
  env::write_trajectories_csv_file(dir + "/t.csv", task, six, labels);
  plot_trajectories(dir + "/t.csv");
  const std::string script = read_text(dir + "/t-trajectories.gp");
  const std::string states = legend_of(script, "t-states.png"), phase = legend_of(script, "t-phase.png");
  for (const std::string& legend : {states, phase})
    for (int k = 0; k < 6; ++k) EXPECT_NE(legend.find(fmt::format("title 'trajectory {}'", k)), std::string::npos) << k;
  EXPECT_NE(states.find("title 'target (projection)'"), std::string::npos);
  EXPECT_EQ(states.find("title 'target'"), std::string::npos);
  EXPECT_NE(states.find("title 'unsafe'"), std::string::npos);
  EXPECT_EQ(states.find("title 'unsafe (projection)'"), std::string::npos);
  EXPECT_NE(phase.find("title 'target'"), std::string::npos);
  EXPECT_EQ(phase.find("title 'target (projection)'"), std::string::npos);
  EXPECT_NE(phase.find("title 'start'"), std::string::npos);
  // No state was marked: no marker is named.
  EXPECT_EQ(script.find("title 'state in an unsafe set'"), std::string::npos);
  EXPECT_EQ(script.find("title 'outside the limits'"), std::string::npos);
  // The title says nothing of projections: the legend names them.
  EXPECT_EQ(script.find("projected"), std::string::npos);

  // Nine trajectories are counted, not named; a marked state names its marker.
  const std::vector<env::Trajectory> nine = lines_along_x1({-0.4, -0.3, -0.2, -0.1, 0, 0.1, 0.2, 0.3, 0.4}, 6, true);
  const std::vector<int> nine_labels = {0, 1, 2, 3, 4, 5, 6, 7, 8};
  env::write_trajectories_csv_file(dir + "/n.csv", task, nine, nine_labels);
  plot_trajectories(dir + "/n.csv");
  const std::string many = read_text(dir + "/n-trajectories.gp");
  EXPECT_NE(legend_of(many, "n-states.png").find("title '9 trajectories'"), std::string::npos);
  EXPECT_EQ(many.find("title 'trajectory 0'"), std::string::npos);
  EXPECT_NE(legend_of(many, "n-states.png").find("title 'state in an unsafe set'"), std::string::npos);
  EXPECT_NE(legend_of(many, "n-phase.png").find("title 'state in an unsafe set'"), std::string::npos);
}

TEST(PlotTrajectories, ThePhaseViewNamesTheSetsOutsideIt) {
  // The data and the target span x2 in [-0.5, 0.5]; the half-plane x2 >= 2.5 lies beyond the
  // view, the slab x1 >= 1.6 inside it.
  const task::Task task = task::task_from_toml(planar_toml() + R"([[unsafe]]
a = [0, -1]
b = -2.5
[[unsafe]]
low = [1.6, -inf]
high = [inf, inf]
)");
  const std::vector<int> labels = {0};
  const std::string dir = testing::make_temp_dir();
  env::write_trajectories_csv_file(dir + "/t.csv", task, lines_along_x1({0.2}, 6, false), labels);
  const TrajectoryPlot plot = plot_trajectories(dir + "/t.csv");
  ASSERT_EQ(plot.notes.size(), 1u);
  EXPECT_NE(plot.notes[0].find("outside this view: unsafe set 1"), std::string::npos) << plot.notes[0];
  EXPECT_EQ(plot.notes[0].find("unsafe set 2"), std::string::npos) << plot.notes[0];
  const std::string script = read_text(dir + "/t-trajectories.gp");
  EXPECT_NE(script.find("set label 'outside this view: unsafe set 1'"), std::string::npos);
}

}  // namespace
}  // namespace dsrl::experiment
