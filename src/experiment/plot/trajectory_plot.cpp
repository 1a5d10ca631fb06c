#include "dsrl/experiment/plot/trajectory_plot.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>

#include "dsrl/core/archive.h"
#include "dsrl/core/error.h"
#include "dsrl/env/trajectory_csv.h"

namespace dsrl::experiment {

namespace fs = std::filesystem;

std::vector<Point2> clip_polygon(const std::vector<Point2>& polygon, double ax, double ay, double b) {
  auto f = [&](const Point2& p) { return ax * p[0] + ay * p[1] - b; };
  std::vector<Point2> out;
  for (std::size_t k = 0; k < polygon.size(); ++k) {
    const Point2& p = polygon[k];
    const Point2& q = polygon[(k + 1) % polygon.size()];
    const double fp = f(p), fq = f(q);
    if (fp <= 0.0) out.push_back(p);
    if ((fp < 0.0 && fq > 0.0) || (fp > 0.0 && fq < 0.0)) {
      const double s = fp / (fp - fq);
      out.push_back({p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])});
    }
  }
  if (out.size() < 3) out.clear();
  return out;
}

std::vector<Point2> clip_half_plane(const PlotRect& view, double ax, double ay, double b) {
  return clip_polygon({{view.x_lo, view.y_lo}, {view.x_hi, view.y_lo}, {view.x_hi, view.y_hi}, {view.x_lo, view.y_hi}},
                      ax, ay, b);
}

namespace {

PlaneShape rectangle_shape(double x0, double y0, double x1, double y1) {
  PlaneShape s;
  s.vertices = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  return s;
}

// Cells of a grid over view whose centres are in the set, merged along each row.
std::vector<PlaneShape> sampled_shapes(const ExpressionSet& set, int i, int j, const PlotRect& view) {
  std::vector<PlaneShape> out;
  Vector x = Vector::Zero(set.dim());
  const double dx = (view.x_hi - view.x_lo) / kExpressionGrid, dy = (view.y_hi - view.y_lo) / kExpressionGrid;
  for (int row = 0; row < kExpressionGrid; ++row) {
    x[j] = view.y_lo + (row + 0.5) * dy;
    int start = -1;
    for (int col = 0; col <= kExpressionGrid; ++col) {
      bool in = false;
      if (col < kExpressionGrid) {
        x[i] = view.x_lo + (col + 0.5) * dx;
        in = set.contains(x);
      }
      if (in && start < 0) start = col;
      if (!in && start >= 0) {
        PlaneShape s = rectangle_shape(view.x_lo + start * dx, view.y_lo + row * dy, view.x_lo + col * dx,
                                       view.y_lo + (row + 1) * dy);
        s.outline = false;
        out.push_back(std::move(s));
        start = -1;
      }
    }
  }
  return out;
}

}  // namespace

std::vector<PlaneShape> plane_shapes(const Region& region, int i, int j, const PlotRect& view,
                                     bool* not_drawn) {
  require(i >= 0 && j >= 0 && i < region.dim() && j < region.dim() && i != j,
          "plane_shapes: coordinates {} and {} of a set in {} dimensions", i, j, region.dim());
  std::vector<PlaneShape> out;
  for (const Region& m : region.members()) {
    if (m.is_ball()) {
      const Vector& c = m.ball().center();
      const double r = m.ball().radius();
      if (c[i] + r < view.x_lo || c[i] - r > view.x_hi || c[j] + r < view.y_lo || c[j] - r > view.y_hi) continue;
      PlaneShape s;
      s.kind = PlaneShape::Kind::ellipse;
      s.center = {c[i], c[j]};
      s.width = s.height = 2.0 * r;
      out.push_back(std::move(s));
    } else if (m.is_box()) {
      const Box& box = m.box();
      const double x0 = std::max(box.low()[i], view.x_lo), x1 = std::min(box.high()[i], view.x_hi);
      const double y0 = std::max(box.low()[j], view.y_lo), y1 = std::min(box.high()[j], view.y_hi);
      if (x0 > x1 || y0 > y1) continue;
      PlaneShape s;
      s.vertices = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
      out.push_back(std::move(s));
    } else if (m.is_coordinate_ball()) {
      const CoordinateBall& ball = m.coordinate_ball();
      std::optional<double> ci, cj;
      for (std::size_t k = 0; k < ball.dims().size(); ++k) {
        if (ball.dims()[k] == i) ci = ball.center()[static_cast<Eigen::Index>(k)];
        if (ball.dims()[k] == j) cj = ball.center()[static_cast<Eigen::Index>(k)];
      }
      const double r = ball.radius();
      if (!ci && !cj) {
        if (not_drawn != nullptr) *not_drawn = true;
        continue;
      }
      if (ci && cj) {
        if (*ci + r < view.x_lo || *ci - r > view.x_hi || *cj + r < view.y_lo || *cj - r > view.y_hi) continue;
        PlaneShape s;
        s.kind = PlaneShape::Kind::ellipse;
        s.center = {*ci, *cj};
        s.width = s.height = 2.0 * r;
        out.push_back(std::move(s));
        continue;
      }
      const double x0 = ci ? std::max(*ci - r, view.x_lo) : view.x_lo, x1 = ci ? std::min(*ci + r, view.x_hi) : view.x_hi;
      const double y0 = cj ? std::max(*cj - r, view.y_lo) : view.y_lo, y1 = cj ? std::min(*cj + r, view.y_hi) : view.y_hi;
      if (x0 > x1 || y0 > y1) continue;
      out.push_back(rectangle_shape(x0, y0, x1, y1));
    } else if (m.is_polytope()) {
      const Polytope& p = m.polytope();
      if (!decided_by(m, std::array<int, 2>{i, j})) {
        if (not_drawn != nullptr) *not_drawn = true;
        continue;
      }
      PlaneShape s = rectangle_shape(view.x_lo, view.y_lo, view.x_hi, view.y_hi);
      for (Eigen::Index r = 0; r < p.A().rows() && !s.vertices.empty(); ++r) {
        s.vertices = clip_polygon(s.vertices, p.A()(r, i), p.A()(r, j), p.b()[r]);
      }
      if (!s.vertices.empty()) out.push_back(std::move(s));
    } else if (m.is_expression()) {
      if (!decided_by(m, std::array<int, 2>{i, j})) {
        if (not_drawn != nullptr) *not_drawn = true;
        continue;
      }
      for (PlaneShape& s : sampled_shapes(m.expression(), i, j, view)) out.push_back(std::move(s));
    } else {
      const HalfSpace& h = m.half_space();
      bool elsewhere = false;
      for (int k = 0; k < h.dim(); ++k) elsewhere = elsewhere || (k != i && k != j && h.a()[k] != 0.0);
      if (elsewhere) {
        if (not_drawn != nullptr) *not_drawn = true;
        continue;
      }
      PlaneShape s;
      s.vertices = clip_half_plane(view, h.a()[i], h.a()[j], h.b());
      if (!s.vertices.empty()) out.push_back(std::move(s));
    }
  }
  return out;
}

std::vector<std::array<double, 2>> coordinate_bands(const Region& region, int i) {
  require(i >= 0 && i < region.dim(), "coordinate_bands: coordinate {} of a set in {} dimensions", i,
          region.dim());
  std::vector<std::array<double, 2>> out;
  for (const Region& m : region.members()) {
    const double lo = m.bounding_box().low()[i], hi = m.bounding_box().high()[i];
    if (std::isinf(lo) && std::isinf(hi)) continue;
    out.push_back({lo, hi});
  }
  return out;
}

bool decided_by(const Region& member, std::span<const int> coordinates) {
  require(!member.is_union(), "decided_by: takes one member of a union, not the union");
  std::vector<bool> chosen(static_cast<std::size_t>(member.dim()), false);
  for (int c : coordinates) {
    require(c >= 0 && c < member.dim(), "decided_by: coordinate {} of a set in {} dimensions", c,
            member.dim());
    chosen[static_cast<std::size_t>(c)] = true;
  }
  for (int k = 0; k < member.dim(); ++k) {
    if (chosen[static_cast<std::size_t>(k)]) continue;
    if (member.is_ball()) return false;
    if (member.is_coordinate_ball()) {
      const auto& dims = member.coordinate_ball().dims();
      if (std::find(dims.begin(), dims.end(), k) != dims.end()) return false;
    }
    if (member.is_polytope() && (member.polytope().A().col(k).array() != 0.0).any()) return false;
    if (member.is_expression()) {
      const auto& used = member.expression().predicate().coordinates();
      if (std::find(used.begin(), used.end(), k) != used.end()) return false;
    }
    if (member.is_half_space() && member.half_space().a()[k] != 0.0) return false;
    if (member.is_box() && (std::isfinite(member.box().low()[k]) || std::isfinite(member.box().high()[k])))
      return false;
  }
  return true;
}

namespace {

constexpr const char* kTarget = "#2ca02c";
constexpr const char* kUnsafe = "#d62728";
constexpr std::array<const char*, 8> kColours = {"#1f77b4", "#ff7f0e", "#9467bd", "#8c564b",
                                                 "#e377c2", "#17becf", "#7f7f7f", "#bcbd22"};
constexpr int kLabelledTrajectories = 8;
// A solid fill for a set the plotted coordinates decide; a hatch for a projection, so that where
// a target's and an unsafe set's projections overlap both stay visible.
constexpr const char* kSolidFill = "fs transparent solid 0.22";
constexpr const char* kTargetProjectionFill = "fs transparent pattern 5";
constexpr const char* kUnsafeProjectionFill = "fs transparent pattern 4";

/// [lo, hi] with a margin, never of zero width.
std::array<double, 2> padded(double lo, double hi) {
  if (!(lo <= hi)) return {-1.0, 1.0};
  double pad = 0.06 * (hi - lo);
  if (pad == 0.0) pad = std::max(0.5, 0.1 * std::abs(lo));
  return {lo - pad, hi + pad};
}

std::string real(double x) { return fmt::format("{:.9g}", x); }

const char* colour_of(bool is_target) { return is_target ? kTarget : kUnsafe; }
const char* fill(bool is_target, bool exact) {
  return exact ? kSolidFill : is_target ? kTargetProjectionFill : kUnsafeProjectionFill;
}

std::string rectangle(double x0, double y0, double x1, double y1, bool is_target, bool exact) {
  const char* colour = colour_of(is_target);
  return fmt::format("set object rect from {},{} to {},{} fc rgb '{}' {} {} back\n", real(x0), real(y0),
                     real(x1), real(y1), colour, fill(is_target, exact),
                     exact ? "noborder" : fmt::format("border lc rgb '{}' dt 2", colour));
}

std::string shape_object(const PlaneShape& s, bool is_target, bool exact) {
  const char* colour = colour_of(is_target);
  const std::string border =
      s.outline ? fmt::format("border lc rgb '{}'{}", colour, exact ? "" : " dt 2") : std::string("noborder");
  const std::string style = fmt::format("fc rgb '{}' {} {} back clip\n", colour, fill(is_target, exact), border);
  if (s.kind == PlaneShape::Kind::ellipse) {
    return fmt::format("set object ellipse center {},{} size {},{} units xy {}", real(s.center[0]),
                       real(s.center[1]), real(s.width), real(s.height), style);
  }
  std::string text = fmt::format("set object polygon from {},{}", real(s.vertices[0][0]), real(s.vertices[0][1]));
  for (std::size_t k = 1; k < s.vertices.size(); ++k)
    text += fmt::format(" to {},{}", real(s.vertices[k][0]), real(s.vertices[k][1]));
  return text + fmt::format(" to {},{} {}", real(s.vertices[0][0]), real(s.vertices[0][1]), style);
}

std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

/// A task's sets in drawing order, each with the name the notes use.
struct NamedSet {
  const Region* region;
  bool is_target;
  std::string name;
};

std::vector<NamedSet> named_sets(const task::Task& task) {
  std::vector<NamedSet> sets{{&task.target(), true, "the target"}};
  const bool several = task.unsafe().size() > 1;
  for (std::size_t u = 0; u < task.unsafe().size(); ++u)
    sets.push_back({&task.unsafe()[u], false, several ? fmt::format("unsafe set {}", u + 1) : "the unsafe set"});
  return sets;
}

std::string member_name(const NamedSet& set, std::size_t member) {
  return set.region->is_union() ? fmt::format("member {} of {}", member + 1, set.name) : set.name;
}

/// Which kinds of set a figure drew, for its legend.
struct Drawn {
  bool target = false, target_projection = false, unsafe = false, unsafe_projection = false;
  void add(bool is_target, bool exact) {
    (is_target ? (exact ? target : target_projection) : (exact ? unsafe : unsafe_projection)) = true;
  }
  std::string key() const {
    std::string text;
    auto entry = [&](bool drawn, bool is_target, bool exact, const char* title) {
      if (!drawn) return;
      const char* colour = colour_of(is_target);
      text += fmt::format("keyentry with boxes {} {}lc rgb '{}' fc rgb '{}' title '{}', \\\n     ",
                          fill(is_target, exact), exact ? "noborder " : "border ", colour, colour, title);
    };
    entry(target, true, true, "target");
    entry(target_projection, true, false, "target (projection)");
    entry(unsafe, false, true, "unsafe");
    entry(unsafe_projection, false, false, "unsafe (projection)");
    return text;
  }
};

/// The legend as a plot of its own on the right of the figure, as tall as the figure: a key
/// attached to one panel is cut to that panel's height and drops entries.
std::string legend_plot(const std::string& entries, double top) {
  return fmt::format(
      "unset object\nunset arrow\nunset label\nunset border\nunset tics\nunset xlabel\nunset ylabel\n"
      "unset title\nunset grid\nset xrange [0:1]\nset yrange [0:1]\n"
      "set lmargin at screen 0.78\nset rmargin at screen 0.995\nset tmargin at screen {0}\n"
      "set bmargin at screen 0.02\nset key at screen 0.78, screen {0} left top Left reverse samplen 2 spacing 1.2\n"
      "plot NaN notitle, \\\n     {1}\n",
      real(top), entries.substr(0, entries.rfind(", \\")));
}

}  // namespace

TrajectoryPlot plot_trajectories(const std::string& csv, const TrajectoryPlotOptions& options) {
  const env::TrajectoryFile file = env::read_trajectories_csv(csv);
  const task::Task& task = file.task;
  const int n = task.state_dim();
  const std::array<int, 2> dims = options.dims.value_or(std::array<int, 2>{1, 2});
  const bool phase = n >= 2;
  if (options.dims || phase) {
    require(dims[0] >= 1 && dims[0] <= n && dims[1] >= 1 && dims[1] <= n,
            "plot: --dims {},{} out of range: task '{}' has states x1..x{}", dims[0], dims[1],
            task.name(), n);
    require(dims[0] != dims[1], "plot: --dims needs two different coordinates (got {},{})", dims[0], dims[1]);
  }
  const fs::path csv_path(csv);
  const fs::path dir = options.out_dir.empty() ? (csv_path.has_parent_path() ? csv_path.parent_path() : fs::path("."))
                                               : fs::path(options.out_dir);
  fs::create_directories(dir);
  std::string stem_name = csv_path.filename().string();
  if (stem_name.size() > 4 && stem_name.ends_with(".csv")) stem_name.resize(stem_name.size() - 4);
  const std::string stem = (dir / stem_name).string();

  // Data per coordinate, and the data file: one block per trajectory.
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> lo(static_cast<std::size_t>(n), inf), hi(static_cast<std::size_t>(n), -inf);
  int max_step = 1;
  bool any_unsafe_mark = false, any_outside_mark = false, any_intervention = false;
  std::string data = "# step x1..xn in_target in_unsafe outside_limits intervened; one block per trajectory\n";
  for (std::size_t t = 0; t < file.trajectories.size(); ++t) {
    const env::Trajectory& tr = file.trajectories[t];
    data += fmt::format("# trajectory {}\n", file.labels[t]);
    for (std::size_t k = 0; k < tr.states.size(); ++k) {
      const Vector& s = tr.states[k];
      if (!s.allFinite()) continue;
      data += fmt::format("{}", k);
      for (int i = 0; i < n; ++i) {
        data += ' ' + fmt::format("{}", s[i]);
        lo[i] = std::min(lo[i], s[i]);
        hi[i] = std::max(hi[i], s[i]);
      }
      const env::StateMarks& marks = tr.marks[k];
      const bool intervened = k < tr.intervened.size() && tr.intervened[k];
      data += fmt::format(" {:d} {:d} {:d} {:d}\n", marks.in_target, marks.in_unsafe, marks.outside_limits, intervened);
      any_intervention = any_intervention || intervened;
      any_unsafe_mark = any_unsafe_mark || marks.in_unsafe;
      any_outside_mark = any_outside_mark || marks.outside_limits;
      max_step = std::max(max_step, static_cast<int>(k));
    }
    data += "\n\n";
  }
  // The view of each coordinate: the data, the target's finite extent, and the edges of unsafe
  // sets near the data (within one data span), so a wall just beyond the trajectories shows.
  std::vector<std::array<double, 2>> range(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    double a = lo[i], b = hi[i];
    for (const auto& band : coordinate_bands(task.target(), i)) {
      if (std::isfinite(band[0])) a = std::min(a, band[0]);
      if (std::isfinite(band[1])) b = std::max(b, band[1]);
    }
    const double span = std::max(b - a, 1e-9), near_lo = a - span, near_hi = b + span;
    for (const Region& u : task.unsafe()) {
      for (const auto& band : coordinate_bands(u, i)) {
        for (double edge : band) {
          if (std::isfinite(edge) && edge >= near_lo && edge <= near_hi) {
            a = std::min(a, edge);
            b = std::max(b, edge);
          }
        }
      }
    }
    range[i] = padded(a, b);
  }

  const std::vector<NamedSet> sets = named_sets(task);
  const int count = static_cast<int>(file.trajectories.size());
  const bool labelled = count <= kLabelledTrajectories;
  auto colour = [&](int k) { return labelled ? std::string(kColours[k % kColours.size()]) : std::string("#b01f77b4"); };
  std::string trajectories_key;
  if (labelled) {
    for (int k = 0; k < count; ++k)
      trajectories_key += fmt::format("keyentry with lines lw 2 lc rgb '{}' title 'trajectory {}', \\\n     ",
                                      colour(k), file.labels[k]);
  } else {
    trajectories_key = fmt::format("keyentry with lines lw 1 lc rgb '{}' title '{} trajectories', \\\n     ",
                                   colour(0), count);
  }
  const std::string unsafe_marker_key =
      any_unsafe_mark ? fmt::format("keyentry with points pt 2 ps 1.3 lw 2 lc rgb '{}' title 'state in an unsafe set', \\\n     ", kUnsafe)
                      : std::string();
  const std::string outside_marker_key =
      any_outside_mark ? "keyentry with points pt 8 ps 1.3 lw 2 lc rgb '#000000' title 'outside the limits', \\\n     " : "";
  // A state where the shield applied its fallback instead of the controller's action.
  const std::string intervention_key =
      any_intervention ? "keyentry with points pt 6 ps 1.1 lw 1.5 lc rgb '#ff7f0e' title 'shield intervened', \\\n     " : "";
  const int intervened_column = 2 + n + 3;
  auto intervention_points = [&](const std::string& dat_file, const std::string& x, int y) {
    if (!any_intervention) return std::string();
    return fmt::format(", \\\n     for [k=0:{0}] {1} index k using {2}:(${3} > 0 ? ${4} : 1/0) with points pt 6 ps 1.1 lw 1.5 lc rgb '#ff7f0e' notitle",
                       count - 1, dat_file, x, intervened_column, y);
  };
  const std::string dat = quoted(stem + "-trajectories.dat");
  const std::string trajectories_title = fmt::format("{} trajector{}", count, count == 1 ? "y" : "ies");
  TrajectoryPlot result;

  std::string gp = "# dsrl plot --trajectories: states over time and a phase portrait\n"
                   "set datafile missing 'nan'\nset grid back lc rgb '#dddddd'\n";
  // States over time: one panel per coordinate, placed by hand so the legend can have a column of
  // the figure's full height.
  const int panel = n <= 3 ? 190 : 150;
  const int height = std::max(420, panel * n + 90);
  const double top = 1.0 - 40.0 / height, bottom = 50.0 / height, slot = (top - bottom) / n;
  gp += fmt::format("set terminal pngcairo size 960,{} font 'Sans,10'\nset output {}\n", height,
                    quoted(stem + "-states.png"));
  gp += fmt::format("set multiplot title {} font 'Sans,12'\n",
                    quoted(fmt::format("{}: states over the steps, {}", task.name(), trajectories_title)));
  gp += "set lmargin at screen 0.09\nset rmargin at screen 0.76\n";
  gp += fmt::format("set xrange [0:{}]\n", max_step);
  bool limit_drawn = false;
  Drawn states_drawn;
  for (int i = 0; i < n; ++i) {
    gp += "unset object\nunset arrow\n";
    gp += fmt::format("set tmargin at screen {}\nset bmargin at screen {}\n", real(top - i * slot),
                      real(top - (i + 1) * slot + 0.045));
    gp += fmt::format("set yrange [{}:{}]\nset ylabel 'x{}'\n", real(range[i][0]), real(range[i][1]), i + 1);
    const std::array<int, 1> coordinate{i};
    for (const NamedSet& set : sets) {
      for (const Region& member : set.region->members()) {
        const bool exact = decided_by(member, coordinate);
        for (const auto& band : coordinate_bands(member, i)) {
          const double a = std::max(band[0], range[i][0]), b = std::min(band[1], range[i][1]);
          if (a > b) continue;
          gp += rectangle(0.0, a, max_step, b, set.is_target, exact);
          states_drawn.add(set.is_target, exact);
        }
      }
    }
    if (task.state_limit()) {
      for (double v : {task.state_limit()->low()[i], task.state_limit()->high()[i]}) {
        if (v > range[i][0] && v < range[i][1]) {
          limit_drawn = true;
          gp += fmt::format("set arrow from graph 0, first {0} to graph 1, first {0} nohead dt 2 lw 1.5 lc rgb '#555555'\n",
                            real(v));
        }
      }
    }
    gp += i + 1 == n ? "set xlabel 'step'\n" : "unset xlabel\n";
    gp += "unset key\n";
    const int column = 2 + i, unsafe_column = 2 + n + 1, outside_column = 2 + n + 2;
    gp += fmt::format("plot for [k=0:{0}] {1} index k using 1:{2} with lines lw {3} lc rgb word(colours, k % {4} + 1) notitle, \\\n     ",
                      count - 1, dat, column, labelled ? 2 : 1, labelled ? kColours.size() : 1);
    gp += fmt::format("for [k=0:{0}] {1} index k using 1:(${2} > 0 ? ${3} : 1/0) with points pt 2 ps 1.3 lw 2 lc rgb '{4}' notitle, \\\n     ",
                      count - 1, dat, unsafe_column, column, kUnsafe);
    gp += fmt::format("for [k=0:{0}] {1} index k using 1:(${2} > 0 ? ${3} : 1/0) with points pt 8 ps 1.3 lw 2 lc rgb '#000000' notitle",
                      count - 1, dat, outside_column, column);
    gp += intervention_points(dat, "1", column) + "\n";
  }
  std::string states_key =
      trajectories_key + states_drawn.key() + unsafe_marker_key + outside_marker_key + intervention_key;
  if (limit_drawn) states_key += "keyentry with lines dt 2 lw 1.5 lc rgb '#555555' title 'state limit', \\\n     ";
  gp += legend_plot(states_key, top);
  gp += "unset multiplot\n";
  std::string colours;
  if (labelled) {
    std::vector<std::string> list(kColours.begin(), kColours.end());
    colours = fmt::format("{}", fmt::join(list, " "));
  } else {
    colours = colour(0);
  }
  gp = fmt::format("colours = '{}'\n", colours) + gp;
  result.figures.push_back(stem + "-states.png");

  if (phase) {
    const int i = dims[0] - 1, j = dims[1] - 1;
    const PlotRect view{range[i][0], range[i][1], range[j][0], range[j][1]};
    const std::array<int, 2> plane{i, j};
    std::vector<std::string> not_drawn, outside, sampled;
    std::string objects;
    Drawn phase_drawn;
    for (const NamedSet& set : sets) {
      const auto members = set.region->members();
      for (std::size_t m = 0; m < members.size(); ++m) {
        bool projects_onto_plane = false;
        const std::vector<PlaneShape> shapes = plane_shapes(members[m], i, j, view, &projects_onto_plane);
        const bool exact = decided_by(members[m], plane);
        for (const PlaneShape& s : shapes) objects += shape_object(s, set.is_target, exact);
        if (!shapes.empty()) phase_drawn.add(set.is_target, exact);
        if (!shapes.empty() && members[m].is_expression()) sampled.push_back(member_name(set, m));
        if (projects_onto_plane) {
          not_drawn.push_back(member_name(set, m));
        } else if (shapes.empty()) {
          outside.push_back(member_name(set, m));
        }
      }
    }
    const double caption_room = outside.empty() && not_drawn.empty() && sampled.empty() ? 0.0 : 0.05;
    gp += "reset\nset datafile missing 'nan'\nset grid back lc rgb '#dddddd'\n";
    gp += fmt::format("set terminal pngcairo size 900,640 font 'Sans,10'\nset output {}\n", quoted(stem + "-phase.png"));
    gp += "set multiplot\n";
    gp += fmt::format("set title {} font 'Sans,12'\n",
                      quoted(fmt::format("{}: x{} against x{}, {}", task.name(), dims[1], dims[0], trajectories_title)));
    gp += fmt::format("set xrange [{}:{}]\nset yrange [{}:{}]\nset xlabel 'x{}'\nset ylabel 'x{}'\n", real(view.x_lo),
                      real(view.x_hi), real(view.y_lo), real(view.y_hi), dims[0], dims[1]);
    gp += fmt::format("set lmargin at screen 0.10\nset rmargin at screen 0.74\nset tmargin at screen 0.92\n"
                      "set bmargin at screen {}\n", real(0.09 + caption_room));
    gp += objects;
    std::vector<std::string> caption;
    if (!outside.empty()) caption.push_back(fmt::format("outside this view: {}", fmt::join(outside, ", ")));
    if (!not_drawn.empty())
      caption.push_back(fmt::format("not drawn (decided by other coordinates too): {}", fmt::join(not_drawn, ", ")));
    if (!sampled.empty())
      caption.push_back(fmt::format("sampled on a {0} x {0} grid: {1}", kExpressionGrid, fmt::join(sampled, ", ")));
    if (!caption.empty())
      gp += fmt::format("set label {} at screen 0.10, screen 0.025 left font 'Sans,9'\n",
                        quoted(fmt::format("{}", fmt::join(caption, "; "))));
    gp += "unset key\n";
    const int cx = 2 + i, cy = 2 + j, unsafe_column = 2 + n + 1;
    gp += fmt::format("plot for [k=0:{0}] {1} index k using {2}:{3} with lines lw {4} lc rgb word(colours, k % {5} + 1) notitle, \\\n     ",
                      count - 1, dat, cx, cy, labelled ? 2 : 1, labelled ? kColours.size() : 1);
    gp += fmt::format("for [k=0:{0}] {1} index k every ::0::0 using {2}:{3} with points pt 7 ps 1.2 lc rgb word(colours, k % {4} + 1) notitle, \\\n     ",
                      count - 1, dat, cx, cy, labelled ? kColours.size() : 1);
    gp += fmt::format("for [k=0:{0}] {1} index k using {2}:(${3} > 0 ? ${4} : 1/0) with points pt 2 ps 1.3 lw 2 lc rgb '{5}' notitle",
                      count - 1, dat, cx, unsafe_column, cy, kUnsafe);
    gp += intervention_points(dat, std::to_string(cx), cy) + "\n";
    const std::string phase_key = trajectories_key + phase_drawn.key() +
                                  "keyentry with points pt 7 ps 1.2 lc rgb '#000000' title 'start', \\\n     " +
                                  unsafe_marker_key + intervention_key;
    gp += legend_plot(phase_key, 0.92);
    gp += "unset multiplot\n";
    result.figures.push_back(stem + "-phase.png");
    for (const std::string& line : caption) result.notes.push_back(fmt::format("{}-phase.png: {}", stem, line));
  }

  write_file_atomically(stem + "-trajectories.dat", data);
  write_file_atomically(stem + "-trajectories.gp", gp);
  const std::string log = stem + "-trajectories.gnuplot.log";
  const std::string command = fmt::format("gnuplot {} > {} 2>&1", quoted(stem + "-trajectories.gp"), quoted(log));
  if (std::system(command.c_str()) != 0) {
    throw Error(fmt::format("plot: gnuplot failed on {}-trajectories.gp (see {})", stem, log));
  }
  std::error_code ignored;
  if (fs::exists(log) && fs::file_size(log, ignored) == 0) fs::remove(log, ignored);
  return result;
}

}  // namespace dsrl::experiment
