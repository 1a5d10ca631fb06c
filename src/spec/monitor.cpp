#include "dsrl/spec/monitor.h"

#include <fmt/format.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <unordered_map>

#include "kernels_internal.h"

namespace dsrl::spec {

using detail::kInf;
using detail::nan_max;
using detail::nan_min;
using detail::SinceWindow;
using detail::SlidingExtremum;

// Each distinct node keeps its robustness at the times its parents need, [lo, hi] (the root
// needs t = 0 only). After sample m, an entry t may still change while t + horizon >= m; only
// those "open" entries are touched. Past operators also keep state across steps (a window over
// final operand values, or the value of a recursion at its last final time), advanced lazily.
struct OnlineMonitor::Impl {
  struct Node {
    FormulaKind kind = FormulaKind::Predicate;
    Comparison comparison = Comparison::Less;
    int a = 0;
    int b = 0;
    int horizon = 0;
    int lo = INT_MAX;
    int hi = -1;
    int values = 0;    // offset into `values`: entry t at values + (t - lo)
    int aux = 0;       // second per-time array: see step()
    int child_begin = 0;
    int child_count = 0;
    bool simple = false;  // every operand has horizon 0: its past values never change
    int program = -1;     // predicate: programs[program] and [program + 1]
    int deque = 0;        // per-step sweep (F/G/O/H over open operand values) in `deque_storage`
    int deque_size = 0;
    int past = -1;        // O/H/S: their state in `pasts`
  };

  // What a past operator keeps across steps, apart from the nodes so that the future operators'
  // per-step loop (the reward's) touches no more memory than before.
  struct Past {
    int window = 0;  // O/H: deque kept across steps, in `deque_storage`
    int window_size = 0;
    int candidates = 0;  // S: SinceWindow candidates in `candidate_storage`, its left window in
    int candidates_size = 0;  // `deque_storage` at `window`
    SlidingExtremum::State window_state;
    SinceWindow::State since_state;
    int done = -1;             // unbounded O/H/S: the last time folded into `final_value`
    double final_value = 0.0;  // their value at `done`
  };

  Formula formula;
  MonitorOptions options;
  int horizon = 0;
  int capacity = 0;
  int signals_needed = 0;
  int length = 0;
  double value = 0.0;
  double last_time = 0.0;  // of the last time-stamped sample of this trace, if has_time
  bool has_time = false;
  int violations = 0;
  std::vector<Node> nodes;
  std::vector<Past> pasts;
  std::vector<int> children;
  std::vector<double> values;
  std::vector<int> deque_storage;
  std::vector<SinceWindow::Candidate> candidate_storage;
  std::vector<detail::ExprProgram> programs;

  static bool is_past_window(FormulaKind k) {
    return k == FormulaKind::Once || k == FormulaKind::Historically;
  }

  Impl(const Formula& f, const MonitorOptions& opts) : formula(f), options(opts) {
    require(opts.max_length >= 0, fmt::format("OnlineMonitor: max_length {} is negative", opts.max_length));
    require(std::isfinite(opts.sampling_period) && opts.sampling_period >= 0,
            "OnlineMonitor: the sampling period must be a finite number of seconds >= 0, got {}",
            opts.sampling_period);
    require(opts.sampling_tolerance >= 0 && opts.sampling_tolerance < 1,
            "OnlineMonitor: the sampling tolerance must be in [0, 1), got {}", opts.sampling_tolerance);
    horizon = f.horizon();
    signals_needed = f.max_signal_index() + 1;
    const long long samples = static_cast<long long>(horizon) + 1;
    capacity =
        static_cast<int>(opts.max_length > 0 ? std::min<long long>(opts.max_length, samples) : samples);

    const std::vector<const Formula*> order = detail::post_order(f);
    std::unordered_map<const detail::FormulaNode*, int> index;
    nodes.resize(order.size());
    for (std::size_t i = 0; i < order.size(); ++i) {
      const Formula& g = *order[i];
      index.emplace(g.node(), static_cast<int>(i));
      Node& node = nodes[i];
      node.kind = g.kind();
      node.horizon = g.horizon();
      node.child_begin = static_cast<int>(children.size());
      node.child_count = static_cast<int>(g.operands().size());
      node.simple = true;
      for (const Formula& c : g.operands()) {
        children.push_back(index.at(c.node()));
        if (c.horizon() > 0) node.simple = false;
      }
      if (g.has_interval()) {
        node.a = g.lower();
        node.b = g.upper();
      }
      if (g.kind() == FormulaKind::Predicate) {
        node.comparison = g.comparison();
        node.program = static_cast<int>(programs.size());
        programs.emplace_back(g.left());
        programs.emplace_back(g.right());
      }
    }

    // Times each node is needed at, parents before children. A past operator may need none of
    // its operand (Y at t = 0 only), so a range can stay empty.
    nodes.back().lo = 0;
    nodes.back().hi = 0;
    for (std::size_t k = nodes.size(); k-- > 0;) {
      const Node& node = nodes[k];
      if (node.lo > node.hi) continue;
      for (int j = 0; j < node.child_count; ++j) {
        Node& c = nodes[static_cast<std::size_t>(children[static_cast<std::size_t>(node.child_begin + j)])];
        long long lo = node.lo, hi = node.hi;
        const long long a = node.a, b = node.b;
        switch (node.kind) {
          case FormulaKind::Eventually:
          case FormulaKind::Always:
            lo += a;
            hi += b;
            break;
          case FormulaKind::Until:
            if (j == 1) lo += a;
            hi += b;
            break;
          case FormulaKind::Next:
            ++lo;
            ++hi;
            break;
          case FormulaKind::Previous:
            lo = std::max(0LL, lo - 1);
            --hi;
            break;
          case FormulaKind::Rise:
          case FormulaKind::Fall:
            lo = std::max(0LL, lo - 1);
            break;
          case FormulaKind::Once:
          case FormulaKind::Historically:
            lo = std::max(0LL, lo - b);
            hi -= a;
            break;
          case FormulaKind::Since:
            lo = std::max(0LL, lo - b);
            if (j == 1) hi -= a;
            break;
          default:
            break;
        }
        if (lo > hi) continue;
        c.lo = std::min<long long>(c.lo, lo);
        c.hi = std::max<long long>(c.hi, hi);
      }
    }

    long long cells = 0;
    long long deque_cells = 0;
    long long candidate_cells = 0;
    const auto take = [](long long& counter, long long n) {
      const long long at = counter;
      counter += n;
      return static_cast<int>(std::min<long long>(at, INT_MAX));
    };
    for (Node& node : nodes) {
      DSRL_ASSERT(node.lo > node.hi || node.hi <= horizon);
      const long long n = stored(node);
      node.values = take(cells, n);
      if (n == 0) continue;
      const long long span = static_cast<long long>(node.b) - node.a + 1;
      if (node.kind == FormulaKind::Until && node.simple) node.aux = take(cells, n);
      if ((node.kind == FormulaKind::Eventually || node.kind == FormulaKind::Always) && !node.simple) {
        node.aux = take(cells, n);
        // The swept part of a window holds only the operand's open entries: at most its horizon.
        node.deque_size = static_cast<int>(std::min<long long>({span, child(node, 0).horizon, capacity}));
        node.deque = take(deque_cells, node.deque_size);
      }
      if (is_past_window(node.kind) || node.kind == FormulaKind::Since) {
        node.past = static_cast<int>(pasts.size());
        pasts.emplace_back();
      }
      if (is_past_window(node.kind) && node.b != kUnbounded) {
        // The window over final operand values, kept across steps.
        Past& past = pasts.back();
        past.window_size = static_cast<int>(std::min(span, stored(child(node, 0))));
        past.window = take(deque_cells, past.window_size);
        if (node.horizon > 0) {
          node.aux = take(cells, n);
          node.deque_size = static_cast<int>(std::min<long long>({span, child(node, 0).horizon, capacity}));
          node.deque = take(deque_cells, node.deque_size);
        }
      }
      if (node.kind == FormulaKind::Since && node.b != kUnbounded && node.horizon == 0) {
        Past& past = pasts.back();
        past.candidates_size = static_cast<int>(std::min(span, stored(child(node, 1))));
        past.candidates = take(candidate_cells, past.candidates_size);
        past.window_size = static_cast<int>(std::min<long long>(node.a, stored(child(node, 0))));
        past.window = take(deque_cells, past.window_size);
      }
    }
    const long long total = cells + deque_cells + candidate_cells;
    require(total <= kMaxMonitorCells,
            fmt::format("OnlineMonitor: a formula with horizon {} needs {} buffer cells (at most {}); "
                        "pass the longest trace length as max_length",
                        horizon, total, kMaxMonitorCells));
    values.assign(static_cast<std::size_t>(cells), 0.0);
    deque_storage.assign(static_cast<std::size_t>(deque_cells), 0);
    candidate_storage.assign(static_cast<std::size_t>(candidate_cells), SinceWindow::Candidate{0, 0.0});
    reset();
  }

  // Entries a node stores: its needed times that fit in the capacity.
  long long stored(const Node& node) const {
    return std::max(0LL, std::min<long long>(node.hi, capacity - 1) - node.lo + 1);
  }

  void reset() {
    // Entries are initialised when their time first comes; past operators' state restarts.
    length = 0;
    has_time = false;
    violations = 0;
    for (const Node& node : nodes) {
      if (node.past < 0) continue;
      Past& past = past_of(node);
      past.window_state = SlidingExtremum::State{};
      past.done = -1;
      past.final_value = node.kind == FormulaKind::Historically ? kInf : -kInf;
      if (node.kind == FormulaKind::Since && node.b != kUnbounded) {
        SinceWindow w = since_window(node);
        w.clear(static_cast<int>(std::max(0LL, static_cast<long long>(node.lo) - node.b)));
        past.since_state = w.state();
      }
    }
  }

  // Entries of a node indexed by time: view[t] for t in [lo, min(hi, capacity - 1)].
  struct View {
    double* data;
    int lo;
    double& operator[](long long t) const { return data[t - lo]; }
  };
  double* entries(const Node& node) { return values.data() + node.values; }
  View view(const Node& node) { return {values.data() + node.values, node.lo}; }
  View aux(const Node& node) { return {values.data() + node.aux, node.lo}; }
  const Node& child(const Node& node, int j) const {
    return nodes[static_cast<std::size_t>(children[static_cast<std::size_t>(node.child_begin + j)])];
  }
  std::span<int> deque_of(const Node& node) {
    return {deque_storage.data() + node.deque, static_cast<std::size_t>(node.deque_size)};
  }
  Past& past_of(const Node& node) { return pasts[static_cast<std::size_t>(node.past)]; }
  std::span<int> window_of(const Node& node) {
    const Past& past = past_of(node);
    return {deque_storage.data() + past.window, static_cast<std::size_t>(past.window_size)};
  }
  SinceWindow since_window(const Node& node) {
    const Past& past = past_of(node);
    const std::span<SinceWindow::Candidate> candidates(candidate_storage.data() + past.candidates,
                                                       static_cast<std::size_t>(past.candidates_size));
    return SinceWindow(candidates, window_of(node), node.a, node.b, options.semantics);
  }

  void step(int m, std::span<const double> sample) {
    for (Node& node : nodes) {
      const int d0 = std::max(node.lo, m - node.horizon);
      const int d1 = std::min(node.hi, m);
      if (d0 > d1) continue;
      const View v = view(node);
      switch (node.kind) {
        case FormulaKind::Predicate: {
          DSRL_ASSERT(d0 == m && d1 == m);
          const auto p = static_cast<std::size_t>(node.program);
          v[m] = detail::compare_robustness(node.comparison, programs[p].evaluate(sample),
                                            programs[p + 1].evaluate(sample));
          break;
        }
        case FormulaKind::Not: {
          const View x = view(child(node, 0));
          for (int t = d0; t <= d1; ++t) v[t] = -x[t];
          break;
        }
        case FormulaKind::And:
        case FormulaKind::Or: {
          const bool conj = node.kind == FormulaKind::And;
          for (int t = d0; t <= d1; ++t) {
            double r = view(child(node, 0))[t];
            for (int j = 1; j < node.child_count; ++j) {
              const double x = view(child(node, j))[t];
              r = conj ? nan_min(r, x) : nan_max(r, x);
            }
            v[t] = r;
          }
          break;
        }
        case FormulaKind::Implies:
        case FormulaKind::Iff:
        case FormulaKind::Xor: {
          const View x0 = view(child(node, 0));
          const View x1 = view(child(node, 1));
          for (int t = d0; t <= d1; ++t)
            v[t] = node.kind == FormulaKind::Implies ? nan_max(-x0[t], x1[t])
                   : node.kind == FormulaKind::Iff   ? detail::negated_distance(x0[t], x1[t])
                                                     : detail::distance(x0[t], x1[t]);
          break;
        }
        case FormulaKind::Next: {
          const View x = view(child(node, 0));
          for (int t = d0; t <= d1; ++t) v[t] = t + 1 <= m ? x[t + 1] : kInf;  // the prefix ends at m
          break;
        }
        case FormulaKind::Previous: {
          const View x = view(child(node, 0));
          for (int t = d0; t <= d1; ++t) v[t] = t > 0 ? x[t - 1] : kInf;
          break;
        }
        case FormulaKind::Rise:
        case FormulaKind::Fall: {
          const View x = view(child(node, 0));
          for (int t = d0; t <= d1; ++t) {
            const double before = t > 0 ? x[t - 1] : 0.0;
            v[t] = node.kind == FormulaKind::Rise ? detail::rise_value(x[t], before, t == 0)
                                                  : detail::fall_value(x[t], before, t == 0);
          }
          break;
        }
        case FormulaKind::Eventually:
        case FormulaKind::Always:
          step_future_window(node, m, d0, d1);
          break;
        case FormulaKind::Until:
          step_until(node, m, d0, d1);
          break;
        case FormulaKind::Once:
        case FormulaKind::Historically:
          if (node.b == kUnbounded) {
            step_recursion(node, m, d0, d1);
          } else {
            step_past_window(node, m, d0, d1);
          }
          break;
        case FormulaKind::Since:
          if (node.b == kUnbounded) {
            step_recursion(node, m, d0, d1);
          } else if (node.horizon == 0) {
            SinceWindow w = since_window(node);
            w.restore(past_of(node).since_state);
            const Node& c0 = child(node, 0);
            const Node& c1 = child(node, 1);
            v[m] = w.advance(m, entries(c0), c0.lo, entries(c1), c1.lo);
            past_of(node).since_state = w.state();
          } else {
            step_since_rescan(node, d0, d1);
          }
          break;
      }
    }
  }

  void step_future_window(Node& node, int m, int d0, int d1) {
    const bool eventually = node.kind == FormulaKind::Eventually;
    const View v = view(node);
    const Node& c = child(node, 0);
    const View x = view(c);
    if (node.simple) {
      // The operand's past values are final, so each open entry only meets x[m].
      for (int t = d0; t <= d1; ++t) {
        if (t == m) v[t] = eventually ? -kInf : kInf;
        if (t + node.a <= m) v[t] = eventually ? nan_max(v[t], x[m]) : nan_min(v[t], x[m]);
      }
      return;
    }
    // Operand entries up to m - h are final: each open entry folds in the one that became
    // final now (acc), and only the operand's h still-open entries are swept.
    const int h = c.horizon;
    const View acc = aux(node);
    const int final_now = m - h;
    SlidingExtremum window(deque_of(node), eventually);
    window.clear(std::max(d0 + node.a, final_now + 1));
    for (int t = d0; t <= d1; ++t) {
      if (t == m) acc[t] = eventually ? -kInf : kInf;
      const long long hi = std::min<long long>(static_cast<long long>(t) + node.b, m);
      if (final_now >= t + node.a && final_now <= hi)
        acc[t] = eventually ? nan_max(acc[t], x[final_now]) : nan_min(acc[t], x[final_now]);
      const int open_lo = std::max(t + node.a, final_now + 1);
      const double open = window.query(entries(c), c.lo, open_lo, static_cast<int>(hi));
      v[t] = eventually ? nan_max(acc[t], open) : nan_min(acc[t], open);
    }
  }

  void step_until(Node& node, int m, int d0, int d1) {
    const View v = view(node);
    const View x1 = view(child(node, 0));
    const View x2 = view(child(node, 1));
    const bool paper = options.semantics == Semantics::Paper;
    if (node.simple) {
      const View running = aux(node);  // min of x1 over [t, m] (paper) or [t, m) (rtamt)
      for (int t = d0; t <= d1; ++t) {
        if (t == m) {
          running[t] = kInf;
          v[t] = -kInf;
        }
        if (paper) {
          running[t] = nan_min(running[t], x1[m]);
          if (t + node.a <= m) v[t] = nan_max(v[t], nan_min(x2[m], running[t]));
        } else {
          if (t + node.a <= m) v[t] = nan_max(v[t], nan_min(x2[m], running[t]));
          running[t] = nan_min(running[t], x1[m]);
        }
      }
      return;
    }
    for (int t = d0; t <= d1; ++t) {
      double prefix_min = kInf;
      double best = -kInf;
      const int last = static_cast<int>(std::min<long long>(static_cast<long long>(t) + node.b, m));
      for (int u = t; u <= last; ++u) {
        if (paper) {
          prefix_min = nan_min(prefix_min, x1[u]);
          if (u >= t + node.a) best = nan_max(best, nan_min(x2[u], prefix_min));
        } else {
          if (u >= t + node.a) best = nan_max(best, nan_min(x2[u], prefix_min));
          prefix_min = nan_min(prefix_min, x1[u]);
        }
      }
      v[t] = best;
    }
  }

  // O[a,b]/H[a,b]: window [max(0, t-b), t-a]. Its part that is final (operand entries up to
  // m - h) is read once, from a deque kept across steps, when the entry opens, and then grows
  // by the one operand value that becomes final each step; the rest is swept as in F/G.
  void step_past_window(Node& node, int m, int d0, int d1) {
    const bool once = node.kind == FormulaKind::Once;
    const View v = view(node);
    const Node& c = child(node, 0);
    const double* x = entries(c);
    const View xv = view(c);
    const int final_now = m - c.horizon;
    SlidingExtremum finals(window_of(node), once);
    finals.restore(past_of(node).window_state);
    const auto window_lo = [&](int t) {
      return static_cast<int>(std::max(0LL, static_cast<long long>(t) - node.b));
    };
    if (node.horizon == 0) {  // the window is final when the entry opens: the one entry is m
      DSRL_ASSERT(d0 == m && d1 == m);
      v[m] = finals.query(x, c.lo, window_lo(m), m - node.a);
    } else {
      const View acc = aux(node);
      SlidingExtremum open_window(deque_of(node), once);
      open_window.clear(std::max(window_lo(d0), final_now + 1));
      for (int t = d0; t <= d1; ++t) {
        const int lo = window_lo(t), hi = t - node.a;
        if (t == m) {
          acc[t] = finals.query(x, c.lo, lo, std::min(hi, final_now));
        } else if (final_now >= lo && final_now <= hi) {
          acc[t] = once ? nan_max(acc[t], xv[final_now]) : nan_min(acc[t], xv[final_now]);
        }
        const double open = open_window.query(x, c.lo, std::max(lo, final_now + 1), hi);
        v[t] = once ? nan_max(acc[t], open) : nan_min(acc[t], open);
      }
    }
    past_of(node).window_state = finals.state();
  }

  // Unbounded O, H and S as recursions from the previous step: O(t) = max(x(t), O(t-1)), and
  // S(t) = max(right'(t), min(left(t), S(t-1))), S(0) = right'(0). The value at the last final
  // time (m - h) is kept; the open ones after it are recomputed from it.
  void step_recursion(Node& node, int m, int d0, int d1) {
    const View v = view(node);
    const View x0 = view(child(node, 0));
    const bool since = node.kind == FormulaKind::Since;
    const bool once = node.kind == FormulaKind::Once;
    const View x1 = since ? view(child(node, 1)) : x0;
    const auto next = [&](int t, double before) {
      if (!since) return once ? nan_max(before, x0[t]) : nan_min(before, x0[t]);
      const double right = detail::until_right(x1[t], x0[t], options.semantics);
      return t == 0 ? right : nan_max(right, nan_min(x0[t], before));
    };
    const int final_time = m - node.horizon;
    Past& past = past_of(node);
    while (past.done < final_time) {
      ++past.done;
      past.final_value = next(past.done, past.final_value);
    }
    double running = past.final_value;
    if (final_time >= d0) v[final_time] = running;
    for (int t = std::max(final_time + 1, 0); t <= d1; ++t) {
      running = next(t, running);
      if (t >= d0) v[t] = running;
    }
  }

  // S[a,b] whose operands are still open: the window as written, O(b) per open entry.
  void step_since_rescan(Node& node, int d0, int d1) {
    const View v = view(node);
    const View x1 = view(child(node, 0));
    const View x2 = view(child(node, 1));
    for (int t = d0; t <= d1; ++t) {
      double best = -kInf;
      double left_min = kInf;  // min of x1 over (u, t]
      const long long first = std::max(0LL, static_cast<long long>(t) - node.b);
      for (long long u = t; u >= first; --u) {
        if (u <= t - node.a)
          best = nan_max(best, nan_min(detail::until_right(x2[u], x1[u], options.semantics), left_min));
        left_min = nan_min(left_min, x1[u]);
      }
      v[t] = best;
    }
  }
};

OnlineMonitor::OnlineMonitor(const Formula& formula, int max_length)
    : OnlineMonitor(formula, MonitorOptions{max_length}) {}

OnlineMonitor::OnlineMonitor(const Formula& formula, const MonitorOptions& options)
    : impl_(std::make_unique<Impl>(formula, options)) {}

OnlineMonitor::OnlineMonitor(const OnlineMonitor& other) : impl_(std::make_unique<Impl>(*other.impl_)) {}
OnlineMonitor& OnlineMonitor::operator=(const OnlineMonitor& other) {
  if (this == &other) return *this;
  // Into the buffers this monitor has: a monitor of the same formula allocates nothing.
  if (impl_) {
    *impl_ = *other.impl_;
  } else {
    impl_ = std::make_unique<Impl>(*other.impl_);
  }
  return *this;
}
OnlineMonitor::OnlineMonitor(OnlineMonitor&&) noexcept = default;
OnlineMonitor& OnlineMonitor::operator=(OnlineMonitor&&) noexcept = default;
OnlineMonitor::~OnlineMonitor() = default;

void OnlineMonitor::reset() { impl_->reset(); }

double OnlineMonitor::update(std::span<const double> sample) {
  Impl& m = *impl_;
  if (sample.size() < static_cast<std::size_t>(m.signals_needed))
    throw InvalidArgument(fmt::format("OnlineMonitor::update: the sample has {} values, the formula "
                                      "uses {} signals",
                                      sample.size(), m.signals_needed));
  if (m.options.max_length > 0 && m.length >= m.options.max_length)
    throw InvalidArgument(fmt::format("OnlineMonitor::update: the trace is longer than max_length {}; "
                                      "call reset() to start a new one",
                                      m.options.max_length));
  // Past the horizon the prefix value is final: later samples cannot change it.
  if (m.length <= m.horizon) {
    m.step(m.length, sample);
    const Impl::Node& root = m.nodes.back();
    m.value = m.values[static_cast<std::size_t>(root.values)];
  }
  ++m.length;
  return m.value;
}

double OnlineMonitor::update(double time, std::span<const double> sample) {
  Impl& m = *impl_;
  if (!std::isfinite(time))
    throw InvalidArgument(fmt::format("OnlineMonitor::update: time {} is not finite", time));
  if (m.has_time && !(time > m.last_time))
    throw InvalidArgument(fmt::format("OnlineMonitor::update: time {} is not after the previous "
                                      "sample's ({})",
                                      time, m.last_time));
  const double period = m.options.sampling_period;
  const bool off_period = m.has_time && period > 0 &&
                          std::fabs((time - m.last_time) - period) > m.options.sampling_tolerance * period;
  const double result = update(sample);
  if (off_period) ++m.violations;
  m.last_time = time;
  m.has_time = true;
  return result;
}

double OnlineMonitor::value() const {
  require(impl_->length > 0, "OnlineMonitor::value: no sample yet (call update() first)");
  return impl_->value;
}

int OnlineMonitor::length() const { return impl_->length; }
int OnlineMonitor::horizon() const { return impl_->horizon; }
int OnlineMonitor::sampling_violations() const { return impl_->violations; }
const Formula& OnlineMonitor::formula() const { return impl_->formula; }
const MonitorOptions& OnlineMonitor::options() const { return impl_->options; }

std::vector<double> prefix_robustness(const Formula& formula, const Trace& trace,
                                      Semantics semantics) {
  MonitorOptions options;
  options.max_length = trace.steps();
  options.semantics = semantics;
  OnlineMonitor monitor(formula, options);
  std::vector<double> values;
  values.reserve(static_cast<std::size_t>(trace.steps()));
  for (int t = 0; t < trace.steps(); ++t) values.push_back(monitor.update(trace.row(t)));
  return values;
}

}  // namespace dsrl::spec
