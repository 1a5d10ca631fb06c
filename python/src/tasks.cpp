// dsrl.Task and its sets (read-only values), the built-in task names, and dsrl.simulate.

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <pybind11/stl.h>

#include <vector>

#include "common.h"
#include "dsrl/core/error.h"
#include "dsrl/core/text.h"
#include "dsrl/env/rollout.h"
#include "dsrl/task/registry.h"
#include "dsrl/task/toml.h"

namespace dsrl::python {
namespace {

Vector state_arg(const task::Task& task, py::handle x, const char* what) {
  return to_vector(x, what, task.state_dim());
}

/// Actions of simulate: (k, m), or (k,) for a one-input plant.
std::vector<Vector> input_sequence(py::handle object, int inputs) {
  const DoubleArray array =
      to_double_array(object, "simulate: actions must be an array of numbers");
  const bool fits = (array.ndim() == 2 && array.shape(1) == inputs) ||
                    (array.ndim() == 1 && inputs == 1);
  if (!fits)
    throw InvalidArgument(fmt::format("simulate: actions have shape {}, expected (steps, {})",
                                      shape_text(array), inputs));
  const py::ssize_t steps = array.shape(0);
  std::vector<Vector> out(static_cast<std::size_t>(steps));
  for (py::ssize_t k = 0; k < steps; ++k)
    out[static_cast<std::size_t>(k)] = Eigen::Map<const Vector>(array.data() + k * inputs, inputs);
  return out;
}

py::dict simulate(py::handle task_object, py::handle x0_object, py::handle actions_object) {
  const task::Task task = to_task(task_object);
  const Vector x0 = state_arg(task, x0_object, "simulate: x0");
  const std::vector<Vector> inputs = input_sequence(actions_object, task.plant().action_dim());
  const env::Trajectory t = env::simulate(task, x0, inputs);
  const auto n = static_cast<py::ssize_t>(t.states.size());
  const py::ssize_t dim = task.state_dim(), m = task.plant().action_dim();
  py::array_t<double> states({n, dim}), actions({n - 1, m});
  py::array_t<bool> in_target(n), in_unsafe(n), outside(n);
  for (py::ssize_t k = 0; k < n; ++k) {
    std::copy_n(t.states[k].data(), dim, states.mutable_data(k, 0));
    in_target.mutable_at(k) = t.marks[k].in_target;
    in_unsafe.mutable_at(k) = t.marks[k].in_unsafe;
    outside.mutable_at(k) = t.marks[k].outside_limits;
    if (k + 1 < n) std::copy_n(t.actions[k].data(), m, actions.mutable_data(k, 0));
  }
  py::dict out;
  out["states"] = states;
  out["actions"] = actions;
  out["in_target"] = in_target;
  out["in_unsafe"] = in_unsafe;
  out["outside_limits"] = outside;
  return out;
}

task::Task task_from_object(py::handle object) {
  if (py::isinstance<task::Task>(object)) return object.cast<const task::Task&>();
  return to_task(object);
}

}  // namespace

void bind_tasks(py::module_& m) {
  py::class_<Box>(m, "Box", "An axis-aligned box {x : low <= x <= high}; bounds may be infinite.")
      .def_property_readonly("low", [](const Box& b) { return to_numpy(b.low()); })
      .def_property_readonly("high", [](const Box& b) { return to_numpy(b.high()); })
      .def_property_readonly("dim", &Box::dim)
      .def_property_readonly("is_bounded", &Box::is_bounded)
      .def("contains",
           [](const Box& b, py::handle x) { return b.contains(to_vector(x, "x", b.dim())); },
           py::arg("x"))
      .def("distance",
           [](const Box& b, py::handle x) { return b.distance(to_vector(x, "x", b.dim())); },
           py::arg("x"), "Euclidean distance from x to the box (0 inside).")
      .def("__repr__", [](const Box& b) {
        return fmt::format("Box(low={}, high={})", vector_text(b.low()), vector_text(b.high()));
      });

  py::class_<Ball>(m, "Ball", "A closed Euclidean ball.")
      .def_property_readonly("center", [](const Ball& b) { return to_numpy(b.center()); })
      .def_property_readonly("radius", &Ball::radius)
      .def_property_readonly("dim", &Ball::dim)
      .def("__repr__", [](const Ball& b) {
        return fmt::format("Ball(center={}, radius={:g})", vector_text(b.center()), b.radius());
      });

  py::class_<HalfSpace>(m, "HalfSpace", "A closed half-space {x : a . x <= b}.")
      .def_property_readonly("a", [](const HalfSpace& h) { return to_numpy(h.a()); })
      .def_property_readonly("b", &HalfSpace::b)
      .def_property_readonly("dim", &HalfSpace::dim)
      .def("__repr__", [](const HalfSpace& h) {
        return fmt::format("HalfSpace(a={}, b={:g})", vector_text(h.a()), h.b());
      });

  py::class_<CoordinateBall>(m, "CoordinateBall",
                             "A closed ball over chosen coordinates {x : ||x[dims] - center|| <= radius}.")
      .def_property_readonly("dims", [](const CoordinateBall& b) {
        std::vector<int> dims;
        for (int i : b.dims()) dims.push_back(i + 1);
        return dims;
      }, "The coordinates, 1-based as in task files.")
      .def_property_readonly("center", [](const CoordinateBall& b) { return to_numpy(b.center()); })
      .def_property_readonly("radius", &CoordinateBall::radius)
      .def_property_readonly("dim", &CoordinateBall::dim)
      .def("__repr__", [](const CoordinateBall& b) {
        std::vector<std::string> dims;
        for (int i : b.dims()) dims.push_back(std::to_string(i + 1));
        return fmt::format("CoordinateBall(dims=[{}], center={}, radius={:g})", fmt::join(dims, ", "),
                           vector_text(b.center()), b.radius());
      });

  py::class_<Polytope>(m, "Polytope", "A closed polytope {x : A x <= b}.")
      .def_property_readonly("A", [](const Polytope& p) {
        py::list rows;
        for (Eigen::Index r = 0; r < p.A().rows(); ++r) rows.append(to_numpy(p.A().row(r).transpose()));
        return rows;
      }, "The rows of A.")
      .def_property_readonly("b", [](const Polytope& p) { return to_numpy(p.b()); })
      .def_property_readonly("dim", &Polytope::dim)
      .def("__repr__", [](const Polytope& p) { return fmt::format("Polytope({} rows)", p.A().rows()); });

  py::class_<ExpressionSet>(m, "ExpressionSet", "The set {x : expr(x) <= 0}.")
      .def_property_readonly("expr", &ExpressionSet::text)
      .def_property_readonly("dim", &ExpressionSet::dim)
      .def("__repr__", [](const ExpressionSet& e) { return fmt::format("ExpressionSet('{} <= 0')", e.text()); });

  py::class_<Region>(m, "Region",
                     "A target or unsafe set: a ball (over all or chosen coordinates), a box, a "
                     "half-space, a polytope, an expression set or a union of these.")
      .def_property_readonly("kind", [](const Region& r) { return to_string(r.kind()); },
                             "'ball', 'box', 'half-space', 'ball over chosen coordinates', 'polytope', "
                             "'expression set' or 'union'.")
      .def_property_readonly("dim", &Region::dim)
      .def_property_readonly("shape",
                             [](const Region& r) -> py::object {
                               switch (r.kind()) {
                                 case Region::Kind::ball: return py::cast(r.ball());
                                 case Region::Kind::box: return py::cast(r.box());
                                 case Region::Kind::half_space: return py::cast(r.half_space());
                                 case Region::Kind::coordinate_ball: return py::cast(r.coordinate_ball());
                                 case Region::Kind::polytope: return py::cast(r.polytope());
                                 case Region::Kind::expression: return py::cast(r.expression());
                                 case Region::Kind::set_union: break;
                               }
                               return py::none();
                             },
                             "The Ball, Box, HalfSpace, CoordinateBall, Polytope or ExpressionSet "
                             "(None for a union).")
      .def_property_readonly("members",
                             [](const Region& r) {
                               return std::vector<Region>(r.members().begin(), r.members().end());
                             },
                             "The sets of a union (the region itself otherwise).")
      .def_property_readonly("bounding_box", &Region::bounding_box)
      .def_property_readonly("has_center", &Region::has_center)
      .def_property_readonly("center", [](const Region& r) { return to_numpy(r.center()); },
                             "The centre of d(s) (a ball or bounded box); raises otherwise.")
      .def_property_readonly("reach_threshold", &Region::reach_threshold)
      .def("contains",
           [](const Region& r, py::handle x) { return r.contains(to_vector(x, "x", r.dim())); },
           py::arg("x"))
      .def("distance",
           [](const Region& r, py::handle x) { return r.distance(to_vector(x, "x", r.dim())); },
           py::arg("x"), "Euclidean distance from x to the set (0 inside).")
      .def("signed_distance",
           [](const Region& r, py::handle x) {
             return r.signed_distance(to_vector(x, "x", r.dim()));
           },
           py::arg("x"), "Positive outside, negative inside.")
      .def("distance_to_center",
           [](const Region& r, py::handle x) {
             return r.distance_to_center(to_vector(x, "x", r.dim()));
           },
           py::arg("x"), "d(s) of the shaping rewards (docs/SEMANTICS.md section 2).")
      .def("__repr__", [](const Region& r) {
        switch (r.kind()) {
          case Region::Kind::ball:
            return fmt::format("Region({})", py::repr(py::cast(r.ball())).cast<std::string>());
          case Region::Kind::box:
            return fmt::format("Region({})", py::repr(py::cast(r.box())).cast<std::string>());
          case Region::Kind::half_space:
            return fmt::format("Region({})",
                               py::repr(py::cast(r.half_space())).cast<std::string>());
          case Region::Kind::coordinate_ball:
            return fmt::format("Region({})", py::repr(py::cast(r.coordinate_ball())).cast<std::string>());
          case Region::Kind::polytope:
            return fmt::format("Region({})", py::repr(py::cast(r.polytope())).cast<std::string>());
          case Region::Kind::expression:
            return fmt::format("Region({})", py::repr(py::cast(r.expression())).cast<std::string>());
          case Region::Kind::set_union: break;
        }
        return fmt::format("Region(union of {})", r.members().size());
      });

  py::class_<task::Task>(m, "Task",
                         "A reach-avoid task with a deadline: Task('dcmotor'), Task('my.toml'), "
                         "Task.from_toml(text).")
      .def(py::init([](py::handle name_or_path) { return task_from_object(name_or_path); }),
           py::arg("name_or_path"))
      .def_static("from_toml",
                  [](const std::string& text, const std::string& source) {
                    return task::task_from_toml(text, source);
                  },
                  py::arg("text"), py::arg("source") = "task text",
                  "A task from the text of a TOML task file (docs/TASKS.md).")
      .def_static("from_file",
                  [](py::handle path) {
                    const py::object p = py::module_::import("os").attr("fspath")(path);
                    return task::task_from_toml_file(p.cast<std::string>());
                  },
                  py::arg("path"))
      .def_property_readonly("name", &task::Task::name)
      .def_property_readonly("description", &task::Task::description)
      .def_property_readonly("kind", &task::Task::kind, "'reach-avoid' or 'reach'.")
      .def_property_readonly("plant", [](const task::Task& t) { return t.plant().kind(); },
                             "The plant's kind: 'linear', 'ode', 'expression-ode', ...")
      .def_property_readonly("dt", &task::Task::dt, "Control period in seconds.")
      .def_property_readonly("state_dim", &task::Task::state_dim)
      .def_property_readonly("action_dim", [](const task::Task& t) { return t.actions().dim(); })
      .def_property_readonly("discrete_actions",
                             [](const task::Task& t) { return t.actions().is_discrete(); })
      .def_property_readonly("num_actions", [](const task::Task& t) { return t.actions().size(); },
                             "Discrete actions: how many (0 for continuous).")
      .def_property_readonly("actions",
                             [](const task::Task& t) {
                               py::list out;
                               for (const Vector& a : t.actions().actions()) out.append(to_numpy(a));
                               return out;
                             },
                             "The discrete action vectors (empty for continuous actions).")
      .def_property_readonly("action_low",
                             [](const task::Task& t) { return to_numpy(t.actions().bounds().low()); })
      .def_property_readonly("action_high",
                             [](const task::Task& t) { return to_numpy(t.actions().bounds().high()); })
      .def_property_readonly("initial", &task::Task::initial)
      .def_property_readonly("target", &task::Task::target)
      .def_property_readonly("unsafe", &task::Task::unsafe)
      .def_property_readonly("state_limit", &task::Task::state_limit)
      .def_property_readonly("observation_box", &task::Task::observation_box)
      .def_property_readonly("deadline", &task::Task::deadline, "The default deadline T.")
      .def_property_readonly("deadlines", &task::Task::deadlines)
      .def_property_readonly("signal_names", &task::Task::signal_names)
      .def_property_readonly("spec_template", &task::Task::spec_template,
                             "The STL spec as stored, '{T}' unexpanded.")
      .def("spec",
           [](const task::Task& t, py::handle deadline) {
             return t.spec(to_deadline(deadline).value_or(t.deadline()));
           },
           py::arg("deadline") = py::none(), "The STL spec with T filled in.")
      .def("within_limits",
           [](const task::Task& t, py::handle x) { return t.within_limits(state_arg(t, x, "x")); },
           py::arg("x"))
      .def("in_unsafe",
           [](const task::Task& t, py::handle x) { return t.in_unsafe(state_arg(t, x, "x")); },
           py::arg("x"))
      .def("in_target",
           [](const task::Task& t, py::handle x) {
             return t.target().contains(state_arg(t, x, "x"));
           },
           py::arg("x"))
      .def("to_toml", &task::task_to_toml, "The fully resolved task as TOML text.")
      .def("__repr__", [](const task::Task& t) {
        return fmt::format("Task('{}': {}, {} states, {} actions, T = {}, dt = {:g})", t.name(),
                           t.kind(), t.state_dim(),
                           t.actions().is_discrete() ? fmt::format("{} discrete", t.actions().size())
                                                     : fmt::format("{} continuous", t.actions().dim()),
                           t.deadline(), t.dt());
      });

  m.def("tasks", &task::builtin_task_names, "The built-in task names.");
  m.def("simulate", &simulate, py::arg("task"), py::arg("x0"), py::arg("actions"),
        "The plant stepped from x0 through the actions (env::simulate): a dict of arrays states "
        "(k+1, n), actions (k, m), in_target, in_unsafe, outside_limits (k+1,).");
}

}  // namespace dsrl::python
