// The TOML task format (docs/TASKS.md), read with toml++ and written back by hand so that the
// output is stable and reads back to the same text.

#include "dsrl/task/toml.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "dsrl/core/archive.h"
#include "dsrl/core/text.h"
#include "dsrl/core/error.h"
#include "dsrl/core/toml.h"

namespace dsrl::task {

namespace {

// ---- reading ----------------------------------------------------------------------------------

// An error whose message already names the file and the key (the reader's own checks); any other
// InvalidArgument raised while reading (by a constructor) gets the file put in front of it.
class FieldError : public InvalidArgument {
 public:
  using InvalidArgument::InvalidArgument;
};

class Reader {
 public:
  explicit Reader(std::string_view source) : source_(source) {}

  [[noreturn]] void fail(const std::string& field, const std::string& message) const {
    throw FieldError(fmt::format("{}: {} {}", source_, field, message));
  }

  void check_keys(const toml::table& table, const std::string& prefix,
                  const std::set<std::string>& allowed) const {
    for (const auto& [key, value] : table) {
      const std::string name(key.str());
      if (!allowed.contains(name)) {
        fail(prefix.empty() ? name : prefix + "." + name,
             fmt::format("is not a known key (expected one of: {})", fmt::join(allowed, ", ")));
      }
    }
  }

  const toml::table& table(const toml::table& parent, const std::string& key,
                           const std::string& field) const {
    const toml::node* node = parent.get(key);
    if (node == nullptr) fail(field, "is missing");
    if (!node->is_table()) fail(field, "must be a table");
    return *node->as_table();
  }

  double number(const toml::node& node, const std::string& field) const {
    if (auto value = node.value<double>(); value && (node.is_floating_point() || node.is_integer())) {
      return *value;
    }
    fail(field, "must be a number");
  }

  double number(const toml::table& parent, const std::string& key, const std::string& field) const {
    const toml::node* node = parent.get(key);
    if (node == nullptr) fail(field, "is missing");
    return number(*node, field);
  }

  long long integer(const toml::table& parent, const std::string& key, const std::string& field) const {
    const toml::node* node = parent.get(key);
    if (node == nullptr) fail(field, "is missing");
    if (!node->is_integer()) fail(field, "must be a whole number");
    return *node->value<long long>();
  }

  std::string string(const toml::table& parent, const std::string& key, const std::string& field) const {
    const toml::node* node = parent.get(key);
    if (node == nullptr) fail(field, "is missing");
    if (!node->is_string()) fail(field, "must be a string");
    return *node->value<std::string>();
  }

  Vector vector(const toml::node* node, const std::string& field) const {
    if (node == nullptr) fail(field, "is missing");
    if (!node->is_array()) fail(field, "must be an array of numbers");
    const toml::array& array = *node->as_array();
    if (array.empty()) fail(field, "must not be empty");
    Vector out(static_cast<Eigen::Index>(array.size()));
    for (std::size_t i = 0; i < array.size(); ++i) {
      out[static_cast<Eigen::Index>(i)] = number(array[i], fmt::format("{}[{}]", field, i + 1));
    }
    return out;
  }

  Vector vector(const toml::table& parent, const std::string& key, const std::string& field) const {
    return vector(parent.get(key), field);
  }

  Matrix matrix(const toml::table& parent, const std::string& key, const std::string& field) const {
    const toml::node* node = parent.get(key);
    if (node == nullptr) fail(field, "is missing");
    if (!node->is_array() || node->as_array()->empty()) fail(field, "must be an array of rows");
    const toml::array& rows = *node->as_array();
    Matrix out;
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const Vector row = vector(&rows[r], fmt::format("{}[{}]", field, r + 1));
      if (r == 0) out.resize(static_cast<Eigen::Index>(rows.size()), row.size());
      if (row.size() != out.cols()) {
        fail(field, fmt::format("row {} has {} entries but row 1 has {}", r + 1, row.size(), out.cols()));
      }
      out.row(static_cast<Eigen::Index>(r)) = row.transpose();
    }
    return out;
  }

  // low and high of the same length; with `bounded`, every entry finite (`why` says what needs it).
  std::pair<Vector, Vector> bounds(const toml::table& table, const std::string& field, bool bounded,
                                   std::string_view why) const {
    check_keys(table, field, {"low", "high"});
    Vector low = vector(table, "low", field + ".low");
    Vector high = vector(table, "high", field + ".high");
    if (high.size() != low.size()) {
      fail(field + ".high", fmt::format("has {} entries but {}.low has {}", high.size(), field, low.size()));
    }
    for (Eigen::Index i = 0; i < low.size(); ++i) {
      for (const auto& [key, value] : {std::pair{"low", low[i]}, std::pair{"high", high[i]}}) {
        const std::string entry = fmt::format("{}.{}[{}]", field, key, i + 1);
        if (std::isnan(value)) fail(entry, "must be a number (got nan)");
        if (bounded && !std::isfinite(value)) fail(entry, fmt::format("must be finite (got {}): {}", value, why));
      }
    }
    return {std::move(low), std::move(high)};
  }

  // A bounded box (initial states, limits, actions).
  Box box(const toml::table& table, const std::string& field, std::string_view why) const {
    auto [low, high] = bounds(table, field, true, why);
    return Box(std::move(low), std::move(high), field);
  }

  // A target or unsafe set of states in n dimensions: a ball (over all coordinates or the chosen
  // `dims`), a box (bounds may be infinite), a half-space a·x <= b, a polytope A x <= b or an
  // expression set expr <= 0. A form is told by its own keys (b belongs to two forms).
  Region region(const toml::table& table, const std::string& field, int n) const {
    struct Form {
      const char* name;
      std::set<std::string> own, keys;
    };
    const std::vector<Form> forms = {{"ball", {"center", "radius", "dims"}, {"center", "radius", "dims"}},
                                     {"box", {"low", "high"}, {"low", "high"}},
                                     {"half-space", {"a"}, {"a", "b"}},
                                     {"polytope", {"A"}, {"A", "b"}},
                                     {"expression set", {"expr"}, {"expr"}}};
    std::vector<const Form*> given;
    for (const Form& form : forms) {
      if (std::any_of(form.own.begin(), form.own.end(), [&](const std::string& k) { return table.contains(k); })) {
        given.push_back(&form);
      }
    }
    if (given.size() > 1) {
      fail(field, fmt::format("has the keys of a {} and of a {}: a set is one of them, not both",
                              given[0]->name, given[1]->name));
    }
    if (given.empty()) {
      fail(field, "needs center and radius (a ball; dims for chosen coordinates), low and high (a box), "
                  "a and b (a half-space a·x <= b), A and b (a polytope A x <= b) or expr (the set expr <= 0)");
    }
    const std::string form = given.front()->name;
    check_keys(table, field, given.front()->keys);
    if (form == "ball") {
      Vector center = vector(table, "center", field + ".center");
      const double radius = number(table, "radius", field + ".radius");
      if (!table.contains("dims")) return Region(Ball(std::move(center), radius, field));
      return Region(CoordinateBall(indices(table, "dims", field + ".dims"), std::move(center), radius, n, field));
    }
    if (form == "half-space") {
      return Region(HalfSpace(vector(table, "a", field + ".a"), number(table, "b", field + ".b"), field));
    }
    if (form == "polytope") {
      Matrix A = matrix(table, "A", field + ".A");
      if (A.cols() != n) fail(field + ".A", fmt::format("has {} columns but the state has {} coordinates", A.cols(), n));
      Vector b = vector(table, "b", field + ".b");
      if (b.size() != A.rows()) fail(field + ".b", fmt::format("has {} entries but {}.A has {} rows", b.size(), field, A.rows()));
      return Region(Polytope(std::move(A), std::move(b), field));
    }
    if (form == "expression set") {
      return Region(ExpressionSet(plant::parse_state_predicate(string(table, "expr", field + ".expr"), n, field), field));
    }
    auto [low, high] = bounds(table, field, false, "");
    if (!low.array().isFinite().any() && !high.array().isFinite().any()) {
      fail(field, "has no finite bound: the box would be the whole space");
    }
    return Region(Box::with_infinite_bounds(std::move(low), std::move(high), field));
  }

  // 1-based whole numbers, returned 0-based.
  std::vector<int> indices(const toml::table& parent, const std::string& key, const std::string& field) const {
    const toml::node* node = parent.get(key);
    if (node == nullptr) fail(field, "is missing");
    if (!node->is_array() || node->as_array()->empty()) fail(field, "must be a non-empty array of state indices (1-based)");
    std::vector<int> out;
    for (std::size_t i = 0; i < node->as_array()->size(); ++i) {
      const toml::node& item = (*node->as_array())[i];
      if (!item.is_integer()) fail(fmt::format("{}[{}]", field, i + 1), "must be a whole number");
      const long long index = *item.value<long long>();
      if (index < 1 || index > std::numeric_limits<int>::max()) {
        fail(fmt::format("{}[{}]", field, i + 1), fmt::format("must be a state index >= 1 (got {})", index));
      }
      out.push_back(static_cast<int>(index) - 1);
    }
    return out;
  }

  // [target] (one set) or [[target]] tables (their union).
  Region target(const toml::table& root, int n) const {
    const toml::node* node = root.get("target");
    if (node == nullptr) fail("target", "is missing");
    if (node->is_table()) return region(*node->as_table(), "target", n);
    if (!node->is_array_of_tables()) {
      fail("target", "must be a [target] table or [[target]] tables (a union of sets)");
    }
    std::vector<Region> members;
    for (std::size_t i = 0; i < node->as_array()->size(); ++i) {
      members.push_back(region(*(*node->as_array())[i].as_table(), fmt::format("target[{}]", i + 1), n));
    }
    for (std::size_t i = 1; i < members.size(); ++i) {
      if (members[i].dim() != members[0].dim()) {
        fail(fmt::format("target[{}]", i + 1),
             fmt::format("has dimension {} but target[1] has {}", members[i].dim(), members[0].dim()));
      }
    }
    return Region::union_of(std::move(members), "target");
  }

 private:
  std::string source_;
};

// state_dim: the initial box's, checked here so that a missing right-hand side is named as such
// rather than as an unknown variable in another one.
std::unique_ptr<plant::Plant> read_plant(const Reader& in, const toml::table& plant, double dt,
                                         int state_dim, int action_dim) {
  const std::string type = in.string(plant, "type", "plant.type");
  if (type == "linear") {
    in.check_keys(plant, "plant", {"type", "time", "A", "B"});
    std::string time = "continuous";
    if (plant.contains("time")) time = in.string(plant, "time", "plant.time");
    if (time != "continuous" && time != "discrete") {
      in.fail("plant.time", fmt::format("must be \"continuous\" or \"discrete\" (got \"{}\")", time));
    }
    Matrix A = in.matrix(plant, "A", "plant.A");
    Matrix B = in.matrix(plant, "B", "plant.B");
    if (!A.allFinite()) in.fail("plant.A", "must be finite");
    if (!B.allFinite()) in.fail("plant.B", "must be finite");
    if (A.rows() != A.cols()) {
      in.fail("plant.A", fmt::format("must be square (got {}x{})", A.rows(), A.cols()));
    }
    if (B.rows() != A.rows()) {
      in.fail("plant.B", fmt::format("has {} rows but plant.A has {}", B.rows(), A.rows()));
    }
    return std::make_unique<plant::LinearPlant>(
        std::move(A), std::move(B), dt,
        time == "continuous" ? plant::LinearPlant::Time::continuous : plant::LinearPlant::Time::discrete);
  }
  if (type == "ode") {
    in.check_keys(plant, "plant", {"type", "rhs", "substeps"});
    const toml::node* rhs = plant.get("rhs");
    if (rhs == nullptr) in.fail("plant.rhs", "is missing");
    if (!rhs->is_array() || rhs->as_array()->empty()) {
      in.fail("plant.rhs", "must be an array of expression strings, one per state");
    }
    std::vector<std::string> expressions;
    for (std::size_t i = 0; i < rhs->as_array()->size(); ++i) {
      const toml::node& item = (*rhs->as_array())[i];
      if (!item.is_string()) in.fail(fmt::format("plant.rhs[{}]", i + 1), "must be a string");
      expressions.push_back(*item.value<std::string>());
    }
    if (static_cast<int>(expressions.size()) != state_dim) {
      in.fail("plant.rhs", fmt::format("has {} entries but the state has {}", expressions.size(), state_dim));
    }
    long long substeps = 4;
    if (plant.contains("substeps")) substeps = in.integer(plant, "substeps", "plant.substeps");
    if (substeps < 1) in.fail("plant.substeps", fmt::format("must be >= 1 (got {})", substeps));
    return std::make_unique<plant::ExpressionOdePlant>(std::move(expressions), action_dim, dt,
                                                       static_cast<int>(substeps));
  }
  if (type == "pendulum") {
    in.check_keys(plant, "plant", {"type"});
    return std::make_unique<plant::PendulumPlant>();
  }
  if (type == "chain") {
    in.check_keys(plant, "plant", {"type", "length"});
    const long long length = in.integer(plant, "length", "plant.length");
    if (length < 1) in.fail("plant.length", fmt::format("must be >= 1 (got {})", length));
    return std::make_unique<plant::ChainPlant>(static_cast<int>(length));
  }
  in.fail("plant.type",
          fmt::format("must be \"linear\", \"ode\", \"pendulum\" or \"chain\" (got \"{}\")", type));
}

// ---- writing ----------------------------------------------------------------------------------

// Shortest text that reads back to the same number. -0 is written as 0: TOML reads "-0" as the
// integer 0, so the sign would not survive a round trip anyway (found by fuzzing).
std::string number_text(double value) { return fmt::format("{}", value == 0.0 ? 0.0 : value); }

// Exact: the text reads back to the same numbers.
std::string toml_vector(const Vector& x) { return vector_text(x, number_text); }

std::string matrix_text(const Matrix& m) {
  std::vector<std::string> rows;
  for (Eigen::Index r = 0; r < m.rows(); ++r) rows.push_back(toml_vector(m.row(r).transpose()));
  return fmt::format("[{}]", fmt::join(rows, ", "));
}

// One set (not a union) under a [header] line. Infinite bounds print as inf / -inf, which TOML
// reads back.
void write_member(std::ostringstream& out, std::string_view header, const Region& set) {
  out << "\n" << header << "\n";
  switch (set.kind()) {
    case Region::Kind::ball:
      out << "center = " << toml_vector(set.ball().center()) << "\n";
      out << "radius = " << number_text(set.ball().radius()) << "\n";
      return;
    case Region::Kind::box:
      out << "low = " << toml_vector(set.box().low()) << "\n";
      out << "high = " << toml_vector(set.box().high()) << "\n";
      return;
    case Region::Kind::half_space:
      out << "a = " << toml_vector(set.half_space().a()) << "\n";
      out << "b = " << number_text(set.half_space().b()) << "\n";
      return;
    case Region::Kind::coordinate_ball: {
      std::vector<int> dims;
      for (int i : set.coordinate_ball().dims()) dims.push_back(i + 1);
      out << "dims = [" << fmt::format("{}", fmt::join(dims, ", ")) << "]\n";
      out << "center = " << toml_vector(set.coordinate_ball().center()) << "\n";
      out << "radius = " << number_text(set.coordinate_ball().radius()) << "\n";
      return;
    }
    case Region::Kind::polytope:
      out << "A = " << matrix_text(set.polytope().A()) << "\n";
      out << "b = " << toml_vector(set.polytope().b()) << "\n";
      return;
    case Region::Kind::expression: out << "expr = " << toml_string(set.expression().text()) << "\n"; return;
    case Region::Kind::set_union: break;
  }
  DSRL_ASSERT(false);
}

// ---- the whole file -----------------------------------------------------------------------

Task read_task(const toml::table& root, const Reader& in) {
  in.check_keys(root, "", {"name", "description", "dt", "deadline", "deadlines", "spec", "plant",
                           "actions", "initial", "target", "unsafe", "limits", "observation"});
  TaskDefinition d;
  d.name = in.string(root, "name", "name");
  if (d.name.empty()) in.fail("name", "must not be empty");
  if (root.contains("description")) d.description = in.string(root, "description", "description");
  const long long deadline = in.integer(root, "deadline", "deadline");
  if (deadline < 1) in.fail("deadline", fmt::format("must be >= 1 (got {})", deadline));
  d.deadline = static_cast<int>(deadline);
  if (const toml::node* node = root.get("deadlines")) {
    if (!node->is_array()) in.fail("deadlines", "must be an array of whole numbers");
    for (std::size_t i = 0; i < node->as_array()->size(); ++i) {
      const toml::node& item = (*node->as_array())[i];
      const std::string field = fmt::format("deadlines[{}]", i + 1);
      if (!item.is_integer()) in.fail(field, "must be a whole number");
      if (*item.value<long long>() < 1) in.fail(field, "must be >= 1");
      d.deadlines.push_back(static_cast<int>(*item.value<long long>()));
    }
  }
  if (root.contains("spec")) d.spec = in.string(root, "spec", "spec");

  const toml::table& actions = in.table(root, "actions", "actions");
  if (actions.contains("set")) {
    in.check_keys(actions, "actions", {"set"});
    const toml::node* set = actions.get("set");
    if (!set->is_array() || set->as_array()->empty()) in.fail("actions.set", "must be a non-empty array of actions");
    std::vector<Vector> choices;
    for (std::size_t i = 0; i < set->as_array()->size(); ++i) {
      choices.push_back(in.vector(&(*set->as_array())[i], fmt::format("actions.set[{}]", i + 1)));
    }
    d.actions = ActionSpace::discrete(std::move(choices));
  } else {
    auto [low, high] = in.bounds(actions, "actions", true, "actions are a bounded box");
    d.actions = ActionSpace::box(std::move(low), std::move(high));
  }

  const toml::table& plant = in.table(root, "plant", "plant");
  const std::string type = in.string(plant, "type", "plant.type");
  const bool builtin_plant = type == "pendulum" || type == "chain";
  double dt = 1.0;
  if (!builtin_plant || root.contains("dt")) {
    dt = in.number(root, "dt", "dt");
    if (!(dt > 0)) in.fail("dt", fmt::format("must be > 0 (got {})", dt));
  }
  d.initial = in.box(in.table(root, "initial", "initial"), "initial", "initial states are drawn from this box");
  d.plant = read_plant(in, plant, dt, d.initial->dim(), d.actions->dim());
  if (builtin_plant && root.contains("dt") && dt != d.plant->dt()) {
    in.fail("dt", fmt::format("must be {} for a {} plant (got {})", d.plant->dt(), type, dt));
  }

  const int n = d.plant->state_dim();
  d.target = in.target(root, n);
  if (const toml::node* unsafe = root.get("unsafe")) {
    if (!unsafe->is_array_of_tables()) in.fail("unsafe", "must be written as [[unsafe]] tables");
    for (std::size_t i = 0; i < unsafe->as_array()->size(); ++i) {
      d.unsafe.push_back(in.region(*(*unsafe->as_array())[i].as_table(), fmt::format("unsafe[{}]", i + 1), n));
    }
  }
  if (root.contains("limits")) {
    d.state_limit = in.box(in.table(root, "limits", "limits"), "limits",
                           "the limits box is bounded (leave [limits] out for no limits)");
  }
  if (root.contains("observation")) {
    const toml::table& observation = in.table(root, "observation", "observation");
    in.check_keys(observation, "observation", {"angles", "scale"});
    if (const toml::node* angles = observation.get("angles")) {
      if (!angles->is_array()) in.fail("observation.angles", "must be an array of state indices (1-based)");
      for (std::size_t i = 0; i < angles->as_array()->size(); ++i) {
        const toml::node& item = (*angles->as_array())[i];
        if (!item.is_integer()) in.fail(fmt::format("observation.angles[{}]", i + 1), "must be a whole number");
        d.features.angles.push_back(static_cast<int>(*item.value<long long>()) - 1);
      }
    }
    if (const toml::node* scale = observation.get("scale")) {
      if (!scale->is_boolean()) in.fail("observation.scale", "must be true or false");
      d.features.scale = *scale->value<bool>();
    }
  }
  return Task(std::move(d));
}

}  // namespace

Task task_from_toml(std::string_view text, std::string_view source) {
  const toml::table root = parse_toml(text, source);
  try {
    return read_task(root, Reader(source));
  } catch (const FieldError& e) {
    throw InvalidArgument(e.what());
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(fmt::format("{}: {}", source, e.what()));
  }
}

Task task_from_toml_file(const std::string& path) {
  const std::string problem = input_file_problem(path, "task file");
  require(problem.empty(), problem);
  return task_from_toml(read_text_file(path, "task file"), path);
}

std::string task_to_toml(const Task& task) {
  std::ostringstream out;
  out << "name = " << toml_string(task.name()) << "\n";
  if (!task.description().empty()) out << "description = " << toml_string(task.description()) << "\n";
  out << "dt = " << number_text(task.dt()) << "\n";
  out << "deadline = " << task.deadline() << "\n";
  out << "deadlines = [" << fmt::format("{}", fmt::join(task.deadlines(), ", ")) << "]\n";
  out << "spec = " << toml_string(task.spec_template()) << "\n";

  out << "\n[plant]\n";
  const plant::Plant& plant = task.plant();
  if (const auto* linear = dynamic_cast<const plant::LinearPlant*>(&plant)) {
    out << "type = \"linear\"\n";
    out << "time = "
        << (linear->time() == plant::LinearPlant::Time::continuous ? "\"continuous\"" : "\"discrete\"")
        << "\n";
    out << "A = " << matrix_text(linear->A()) << "\n";
    out << "B = " << matrix_text(linear->B()) << "\n";
  } else if (const auto* ode = dynamic_cast<const plant::OdePlant*>(&plant)) {
    std::vector<std::string> expressions;
    if (const auto* parsed = dynamic_cast<const plant::ExpressionOdePlant*>(ode)) {
      expressions = parsed->expressions();
    } else if (dynamic_cast<const plant::AttitudePlant*>(ode) != nullptr) {
      expressions = plant::AttitudePlant::rhs_expressions();
    } else {
      throw InvalidArgument(fmt::format("task '{}': its ODE plant cannot be written as TOML", task.name()));
    }
    std::vector<std::string> items;
    for (const auto& e : expressions) items.push_back(toml_string(e));
    out << "type = \"ode\"\n";
    out << "rhs = [" << fmt::format("{}", fmt::join(items, ", ")) << "]\n";
    out << "substeps = " << ode->substeps() << "\n";
  } else if (dynamic_cast<const plant::PendulumPlant*>(&plant) != nullptr) {
    out << "type = \"pendulum\"\n";
  } else if (const auto* chain = dynamic_cast<const plant::ChainPlant*>(&plant)) {
    out << "type = \"chain\"\n";
    out << "length = " << chain->length() << "\n";
  } else {
    throw InvalidArgument(fmt::format("task '{}': its plant cannot be written as TOML", task.name()));
  }

  out << "\n[actions]\n";
  if (task.actions().is_discrete()) {
    std::vector<std::string> items;
    for (const Vector& a : task.actions().actions()) items.push_back(toml_vector(a));
    out << "set = [" << fmt::format("{}", fmt::join(items, ", ")) << "]\n";
  } else {
    out << "low = " << toml_vector(task.actions().bounds().low()) << "\n";
    out << "high = " << toml_vector(task.actions().bounds().high()) << "\n";
  }
  out << "\n[initial]\n";
  out << "low = " << toml_vector(task.initial().low()) << "\n";
  out << "high = " << toml_vector(task.initial().high()) << "\n";
  for (const Region& member : task.target().members()) {
    write_member(out, task.target().is_union() ? "[[target]]" : "[target]", member);
  }
  for (const Region& set : task.unsafe()) write_member(out, "[[unsafe]]", set);
  if (task.state_limit()) {
    out << "\n[limits]\n";
    out << "low = " << toml_vector(task.state_limit()->low()) << "\n";
    out << "high = " << toml_vector(task.state_limit()->high()) << "\n";
  }
  const ObservationFeatures& features = task.features();
  if (!features.angles.empty() || !features.scale) {
    out << "\n[observation]\n";
    std::vector<int> angles;
    for (int index : features.angles) angles.push_back(index + 1);
    out << "angles = [" << fmt::format("{}", fmt::join(angles, ", ")) << "]\n";
    out << "scale = " << (features.scale ? "true" : "false") << "\n";
  }
  return out.str();
}

}  // namespace dsrl::task
