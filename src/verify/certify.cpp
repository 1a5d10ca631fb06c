#include "dsrl/verify/certification/certify.h"

#include <fmt/format.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <atomic>
#include <exception>
#include <memory>
#include <mutex>
#include <queue>
#include <thread>

#include "certify_cell_internal.h"
#include "dsrl/core/error.h"

namespace dsrl::verify {

std::string to_string(CellStatus status) {
  switch (status) {
    case CellStatus::safe: return "safe";
    case CellStatus::fail: return "fail";
    case CellStatus::undecided: return "undecided";
  }
  DSRL_ASSERT(false);
  return "";
}

std::optional<CellStatus> CertifyResult::status_at(const Eigen::Ref<const Vector>& x) const {
  for (const Cell& cell : leaves)
    if (cell.box.contains(x)) return cell.status;
  return std::nullopt;
}

namespace {

// Volume over the coordinates where the root box has non-zero width.
double volume(const Box& box, const std::vector<int>& dims) {
  double v = 1.0;
  for (int i : dims) v *= box.high()[i] - box.low()[i];
  return v;
}

struct Pending {
  Cell cell;
  Vector sensitivity;
  double volume = 0.0;
  std::int64_t order = 0;
};

struct LargerFirst {
  bool operator()(const Pending& a, const Pending& b) const {
    if (a.volume != b.volume) return a.volume < b.volume;
    return a.order > b.order;
  }
};

bool inside(const Box& inner, const Box& outer) {
  return inner.dim() == outer.dim() && (inner.low().array() >= outer.low().array()).all() &&
         (inner.high().array() <= outer.high().array()).all();
}

}  // namespace

CertifyResult certify(const Subject& subject, const CertifyConfig& config) {
  require(config.tolerance >= 0.0 && config.tolerance <= 1.0,
          "certify: tolerance must be in [0, 1] (got {})", config.tolerance);
  require(config.max_seconds > 0.0, "certify: max seconds must be > 0 (got {})", config.max_seconds);
  require(config.max_cells >= 1, "certify: max cells must be >= 1 (got {})", config.max_cells);
  require(config.max_depth >= 0, "certify: max depth must be >= 0 (got {})", config.max_depth);
  require(config.refine_depth >= 0 && config.refine_depth <= 20,
          "certify: refine depth must be in 0..20 (got {})", config.refine_depth);
  const task::Task& task = subject.env.task();
  const Box root = config.box.value_or(task.initial());
  require(inside(root, task.initial()),
          "certify: the box to certify must lie inside task '{}''s initial box", task.name());
  require(config.threads >= 1 && config.threads <= 256, "certify: threads must be in 1..256 (got {})",
          config.threads);
  // One closed loop per worker (each keeps the sets of the cell it analyses).
  std::vector<std::unique_ptr<ClosedLoop>> loops;
  for (int t = 0; t < config.threads; ++t)
    loops.push_back(std::make_unique<ClosedLoop>(subject, config.bounds));
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };

  std::vector<int> dims;
  for (int i = 0; i < root.dim(); ++i)
    if (root.high()[i] > root.low()[i]) dims.push_back(i);
  const double total = volume(root, dims);

  CertifyResult result;
  result.task = task.name();
  result.deadline = subject.env.deadline();
  double safe = 0.0, fail = 0.0, open = total;
  std::priority_queue<Pending, std::vector<Pending>, LargerFirst> queue;
  std::int64_t order = 0;
  auto settle = [&](Cell cell, const Vector& sensitivity) {
    const double v = volume(cell.box, dims);
    if (cell.status == CellStatus::undecided) {
      queue.push(Pending{std::move(cell), sensitivity, v, order++});
      return;
    }
    (cell.status == CellStatus::safe ? safe : fail) += v;
    open -= v;
    result.leaves.push_back(std::move(cell));
  };
  // Analyses the cells (in parallel) and settles them in order, so that the result does not
  // depend on the thread count.
  std::vector<CellAnalysis> analyses;
  auto add_all = [&](std::vector<Cell>& cells) {
    analyses.assign(cells.size(), CellAnalysis{});
    std::atomic<std::size_t> next{0};
    std::exception_ptr failure;
    std::mutex failure_mutex;
    auto work = [&](ClosedLoop& loop) {
      try {
        for (std::size_t i = next++; i < cells.size(); i = next++)
          analyses[i] = loop.analyze(cells[i].box, config.refine_depth);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
        next = cells.size();
      }
    };
    const int workers = std::min<int>(config.threads, static_cast<int>(cells.size()));
    std::vector<std::thread> pool;
    for (int t = 1; t < workers; ++t) pool.emplace_back(work, std::ref(*loops[static_cast<std::size_t>(t)]));
    work(*loops[0]);
    for (std::thread& t : pool) t.join();
    if (failure) std::rethrow_exception(failure);
    for (std::size_t i = 0; i < cells.size(); ++i) {
      CellAnalysis& a = analyses[i];
      Cell& cell = cells[i];
      ++result.cells;
      if (a.parts.empty()) {
        cell.status = a.status;
        cell.step = a.step;
        settle(std::move(cell), a.sensitivity);
        continue;
      }
      for (Cell& part : a.parts) {
        part.depth += cell.depth;
        settle(std::move(part), a.sensitivity);
      }
    }
  };
  std::vector<Cell> batch{Cell{root, CellStatus::undecided, 0, 0}};
  add_all(batch);

  // Rounds of the largest undecided cells, each bisected; a round is small enough that the
  // budgets are checked often.
  const std::size_t round = static_cast<std::size_t>(16 * config.threads);
  std::vector<Pending> deepest;
  result.stopped_by = "";
  while (!queue.empty()) {
    if (open <= config.tolerance * total) {
      result.stopped_by = "tolerance";
      break;
    }
    if (elapsed() >= config.max_seconds) {
      result.stopped_by = "max-seconds";
      break;
    }
    if (result.cells + 2 > config.max_cells) {
      result.stopped_by = "max-cells";
      break;
    }
    batch.clear();
    while (!queue.empty() && batch.size() < 2 * round &&
           result.cells + static_cast<std::int64_t>(batch.size()) + 2 <= config.max_cells) {
      Pending item = queue.top();
      queue.pop();
      if (item.cell.depth >= config.max_depth || dims.empty()) {
        deepest.push_back(std::move(item));
        continue;
      }
      // Bisect the coordinate that contributed most to the undecided steps (the sensitivities
      // are in the state's units at those steps).
      int split = dims.front();
      for (int i : dims)
        if (item.sensitivity[i] > item.sensitivity[split]) split = i;
      const Box& b = item.cell.box;
      const double mid = 0.5 * (b.low()[split] + b.high()[split]);
      Vector high = b.high(), low = b.low();
      high[split] = mid;
      low[split] = mid;
      open -= item.volume;
      const int depth = item.cell.depth + 1;
      const Box left(b.low(), high), right(low, b.high());
      open += volume(left, dims) + volume(right, dims);
      batch.push_back(Cell{left, CellStatus::undecided, 0, depth});
      batch.push_back(Cell{right, CellStatus::undecided, 0, depth});
    }
    if (!batch.empty()) add_all(batch);
  }
  if (result.stopped_by.empty()) result.stopped_by = deepest.empty() ? "decided" : "max-depth";
  while (!queue.empty()) {
    deepest.push_back(queue.top());
    queue.pop();
  }
  for (Pending& p : deepest) result.leaves.push_back(std::move(p.cell));
  if (total > 0.0) {
    result.certified_safe_fraction = safe / total;
    result.certified_fail_fraction = fail / total;
    result.undecided_fraction = std::max(0.0, 1.0 - result.certified_safe_fraction -
                                                  result.certified_fail_fraction);
  } else {
    // A point: the one cell decides.
    const CellStatus s = result.leaves.front().status;
    result.certified_safe_fraction = s == CellStatus::safe;
    result.certified_fail_fraction = s == CellStatus::fail;
    result.undecided_fraction = s == CellStatus::undecided;
  }
  result.seconds = elapsed();
  return result;
}

nlohmann::json to_json(const CertifyResult& r) {
  return {{"certified_safe_fraction", r.certified_safe_fraction},
          {"certified_fail_fraction", r.certified_fail_fraction},
          {"undecided_fraction", r.undecided_fraction},
          {"cells", r.cells},
          {"seconds", r.seconds},
          {"task", r.task},
          {"deadline", r.deadline},
          {"stopped_by", r.stopped_by},
          {"leaves", r.leaves.size()}};
}

void write_cells_csv(std::ostream& out, const CertifyResult& result) {
  require(!result.leaves.empty(), "cells: the result has no cells");
  const int n = result.leaves.front().box.dim();
  for (int i = 1; i <= n; ++i) out << "low_" << i << ',';
  for (int i = 1; i <= n; ++i) out << "high_" << i << ',';
  out << "status,step,depth\n";
  for (const Cell& c : result.leaves) {
    for (int i = 0; i < n; ++i) out << fmt::format("{},", c.box.low()[i]);
    for (int i = 0; i < n; ++i) out << fmt::format("{},", c.box.high()[i]);
    out << to_string(c.status) << ',' << c.step << ',' << c.depth << '\n';
  }
}

void plot_cells_slice(const CertifyResult& result, int x, int y, const Vector& at,
                      const std::string& png_path) {
  require(!result.leaves.empty(), "plot: the result has no cells");
  const int n = result.leaves.front().box.dim();
  require(x >= 0 && x < n && y >= 0 && y < n && x != y,
          "plot: slice coordinates must be two different numbers in 1..{}", n);
  require(at.size() == n, "plot: the slice point has {} entries, the state {}", at.size(), n);
  namespace fs = std::filesystem;
  const fs::path png(png_path);
  const fs::path dat = fs::path(png).replace_extension(".dat");
  const fs::path gp = fs::path(png).replace_extension(".gp");
  {
    std::ofstream d(dat);
    if (!d) throw Error(fmt::format("plot: cannot write {}", dat.string()));
    d << "# x_lo x_hi y_lo y_hi status(0 safe, 1 fail, 2 undecided)\n";
    for (const Cell& c : result.leaves) {
      bool cut = true;
      for (int i = 0; i < n; ++i) {
        if (i == x || i == y) continue;
        cut = cut && c.box.low()[i] <= at[i] && at[i] <= c.box.high()[i];
      }
      if (!cut) continue;
      d << fmt::format("{} {} {} {} {}\n", c.box.low()[x], c.box.high()[x], c.box.low()[y],
                       c.box.high()[y], static_cast<int>(c.status));
    }
    if (!d) throw Error(fmt::format("plot: writing {} failed", dat.string()));
  }
  std::string fixed;
  for (int i = 0; i < n; ++i)
    if (i != x && i != y) fixed += fmt::format("{}x{} = {:.4g}", fixed.empty() ? "" : ", ", i + 1, at[i]);
  {
    std::ofstream g(gp);
    if (!g) throw Error(fmt::format("plot: cannot write {}", gp.string()));
    g << "set terminal pngcairo size 900,700 noenhanced\n"
      << fmt::format("set output '{}'\n", png.filename().string())
      << fmt::format("set title '{} T={}: certified safe {:.4f}, fail {:.4f}, undecided {:.4f}{}'\n",
                     result.task, result.deadline, result.certified_safe_fraction,
                     result.certified_fail_fraction, result.undecided_fraction,
                     fixed.empty() ? "" : " (" + fixed + ")")
      << fmt::format("set xlabel 'x{}'\nset ylabel 'x{}'\n", x + 1, y + 1)
      << "set palette defined (0 '#2ca02c', 1 '#d62728', 2 '#bbbbbb')\nset cbrange [0:2]\n"
      << "unset colorbox\nset key off\n"
      << fmt::format("plot '{}' using (($1+$2)/2):(($3+$4)/2):(($2-$1)/2):(($4-$3)/2):5 "
                     "with boxxyerror fs solid 1.0 noborder lc palette\n",
                     dat.filename().string());
    if (!g) throw Error(fmt::format("plot: writing {} failed", gp.string()));
  }
  const fs::path dir = png.has_parent_path() ? png.parent_path() : fs::path(".");
  const fs::path log = fs::path(png).replace_extension(".log");
  const std::string command = fmt::format("cd '{}' && gnuplot '{}' > '{}' 2>&1", dir.string(),
                                          gp.filename().string(), log.filename().string());
  if (std::system(command.c_str()) != 0)
    throw Error(fmt::format("plot: gnuplot failed (see {})", log.string()));
  std::error_code ignored;
  fs::remove(log, ignored);
}

}  // namespace dsrl::verify
