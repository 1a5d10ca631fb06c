#pragma once
// Pictures of closed-loop trajectories (what dsrl eval/rollout/simulate --trajectories write):
// every state coordinate over the steps with the target and unsafe sets as bands, and a phase
// portrait of two chosen coordinates with the sets drawn — balls as circles, boxes as rectangles,
// half-planes as polygons, unbounded sets clipped to the plot. A set whose membership the plotted
// coordinates decide alone is drawn solid; any other set only as its projection (its extent along
// the coordinates), hatched and named so in the legend, because a state inside a projection may
// be far from the set itself. The legend lists every trajectory (or says how many), every kind of
// set and every marker drawn, and the phase portrait names the sets that lie outside its view.
// Rendered by gnuplot from a data file and a script written beside the PNGs (so a figure can be
// restyled by hand).

#include <span>

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "dsrl/core/sets.h"

namespace dsrl::experiment {

/// A rectangle of the plane: x in [x_lo, x_hi], y in [y_lo, y_hi].
struct PlotRect {
  double x_lo = 0.0, x_hi = 1.0, y_lo = 0.0, y_hi = 1.0;
};
using Point2 = std::array<double, 2>;

/// One set, or one member of a union, as drawn on the plane of two state coordinates.
struct PlaneShape {
  enum class Kind { ellipse, polygon };
  Kind kind = Kind::polygon;
  Point2 center{};               ///< ellipse: the centre
  double width = 0.0, height = 0.0;  ///< ellipse: the axes' full lengths (a ball: 2r and 2r)
  std::vector<Point2> vertices;  ///< polygon: counter-clockwise, not closed
  /// False for the cells of a sampled set (an expression set), whose edges are not the set's.
  bool outline = true;
};

/// Rows and columns of the grid an expression set is sampled on in a plane.
constexpr int kExpressionGrid = 200;

/// The projection of `region` onto state coordinates (i, j), 0-based, within `view`: a ball is a
/// disc (an ellipse of 2r by 2r), a box a rectangle clipped to view, a half-space whose normal
/// lies in the (i, j) plane the half-plane clipped to view; a ball over chosen coordinates a disc
/// when i and j are both among them and a strip when one is; a polytope whose rows involve only
/// i and j the polygon they cut from view; an expression set of x_i and x_j alone the cells of a
/// kExpressionGrid x kExpressionGrid sample of view whose centres are in it (rows merged; no
/// outline); nothing for a member outside the view. A half-space, a polytope or an expression set
/// that also depends on other coordinates, and a ball over coordinates that include neither i nor
/// j, give no shape, and *not_drawn (if given) is set.
std::vector<PlaneShape> plane_shapes(const Region& region, int i, int j, const PlotRect& view,
                                     bool* not_drawn = nullptr);

/// The part of `view` where ax * x + ay * y <= b, counter-clockwise (empty if there is none).
std::vector<Point2> clip_half_plane(const PlotRect& view, double ax, double ay, double b);
/// The part of a convex polygon (counter-clockwise) where ax * x + ay * y <= b (empty if there is
/// none).
std::vector<Point2> clip_polygon(const std::vector<Point2>& polygon, double ax, double ay, double b);

/// The extent of `region` along state coordinate i, per member of a union: [lo, hi], infinite
/// where the set is unbounded; none for a member that spans the whole axis.
std::vector<std::array<double, 2>> coordinate_bands(const Region& region, int i);

/// Whether membership in `member` (not a union) is decided by the given state coordinates
/// (0-based) alone: a box unbounded in every other coordinate, a ball (over all or chosen
/// coordinates) over no other coordinate, a half-space whose normal and a polytope whose rows have
/// no other component, an expression set that uses no other coordinate.
/// @throws InvalidArgument if member is a union or a coordinate is out of range.
bool decided_by(const Region& member, std::span<const int> coordinates);

struct TrajectoryPlotOptions {
  std::string out_dir;  ///< where the figures go (default: the CSV's folder)
  /// The phase portrait's coordinates, 1-based (x_dim across, y_dim up); none: 1 and 2.
  std::optional<std::array<int, 2>> dims;
};

struct TrajectoryPlot {
  /// STEM-states.png and, for tasks with at least two states, STEM-phase.png (STEM: the CSV's
  /// name without .csv), with STEM-trajectories.dat and STEM-trajectories.gp beside them.
  std::vector<std::string> figures;
  std::vector<std::string> notes;  ///< sets that could not be drawn, and why
};

/// Plots the trajectories in `csv` (env/trajectory_csv.h).
/// @throws ParseError if the file is not a trajectories file; InvalidArgument if a dimension is
/// out of range or the two are equal; Error if gnuplot fails (its messages are in
/// STEM-trajectories.gnuplot.log).
TrajectoryPlot plot_trajectories(const std::string& csv, const TrajectoryPlotOptions& options = {});

}  // namespace dsrl::experiment
