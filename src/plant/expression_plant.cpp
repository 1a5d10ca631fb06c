// ODE plants from right-hand-side text, evaluated with muparser (Debian's libmuparser): a
// well-kept expression library, so task files need no parser of our own.

#include <fmt/format.h>
#include <muParser.h>

#include <algorithm>
#include <mutex>

#include "dsrl/core/error.h"
#include "dsrl/plant/plant.h"

namespace dsrl::plant {

namespace {

// The variables and functions an expression may use, for the message about an unknown symbol.
std::string known_symbols(const mu::Parser& parser) {
  std::string variables, functions;
  for (const auto& [name, address] : parser.GetVar()) variables += (variables.empty() ? "" : ", ") + name;
  for (const auto& [name, callback] : parser.GetFunDef())
    functions += (functions.empty() ? "" : ", ") + name;
  return fmt::format("{}; functions {}", variables, functions);
}

// A muparser parser of one expression whose variables x1..xn read from x.
struct StateParser {
  std::vector<double> x;
  mu::Parser parser;

  StateParser(const std::string& text, int state_dim) : x(static_cast<std::size_t>(state_dim), 0.0) {
    for (std::size_t j = 0; j < x.size(); ++j) parser.DefineVar(fmt::format("x{}", j + 1), &x[j]);
    parser.SetExpr(text);
    parser.Eval();
  }
};

class MuparserPredicate final : public StatePredicate {
 public:
  MuparserPredicate(const std::string& text, int state_dim, std::string_view what)
      : text_(text), dim_(state_dim) {
    std::unique_ptr<StateParser> first;
    try {
      first = std::make_unique<StateParser>(text, state_dim);
    } catch (const mu::Parser::exception_type& e) {
      std::string message = fmt::format("{}: expr '{}': {}", what, text, e.GetMsg());
      if (e.GetCode() == mu::ecUNASSIGNABLE_TOKEN) {
        mu::Parser names;
        std::vector<double> x(static_cast<std::size_t>(state_dim), 0.0);
        for (std::size_t j = 0; j < x.size(); ++j) names.DefineVar(fmt::format("x{}", j + 1), &x[j]);
        message += fmt::format(" (known symbols: {}; constants _pi, _e)", known_symbols(names));
      }
      throw InvalidArgument(message);
    }
    int results = 0;
    first->parser.Eval(results);
    require(results == 1, fmt::format("{}: expr '{}' gives {} values; a set needs one expression", what,
                                      text, results));
    for (const auto& [name, address] : first->parser.GetUsedVar()) {
      coordinates_.push_back(std::stoi(name.substr(1)) - 1);
    }
    std::sort(coordinates_.begin(), coordinates_.end());
    pool_.push_back(std::move(first));
  }

  int dim() const override { return dim_; }
  const std::string& text() const override { return text_; }
  const std::vector<int>& coordinates() const override { return coordinates_; }

  double value(const Eigen::Ref<const Vector>& x) const override {
    DSRL_ASSERT(x.size() == dim_);
    std::unique_ptr<StateParser> parser;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (!pool_.empty()) {
        parser = std::move(pool_.back());
        pool_.pop_back();
      }
    }
    // The text parsed once already, so a parser made for another thread cannot throw.
    if (!parser) parser = std::make_unique<StateParser>(text_, dim_);
    for (Eigen::Index i = 0; i < x.size(); ++i) parser->x[static_cast<std::size_t>(i)] = x[i];
    const double g = parser->parser.Eval();
    const std::lock_guard<std::mutex> lock(mutex_);
    pool_.push_back(std::move(parser));
    return g;
  }

 private:
  std::string text_;
  int dim_;
  std::vector<int> coordinates_;
  mutable std::mutex mutex_;
  mutable std::vector<std::unique_ptr<StateParser>> pool_;
};

}  // namespace

std::shared_ptr<const StatePredicate> parse_state_predicate(const std::string& text, int state_dim,
                                                            std::string_view what) {
  require(state_dim >= 1, fmt::format("{}: the state has no coordinates", what));
  return std::make_shared<MuparserPredicate>(text, state_dim, what);
}

struct ExpressionOdePlant::Evaluator {
  // muparser binds variables by address: the parsers read x and u from these buffers.
  std::vector<double> x, u;
  std::vector<mu::Parser> parsers;

  Evaluator(const std::vector<std::string>& expressions, int action_dim)
      : x(expressions.size(), 0.0), u(static_cast<std::size_t>(action_dim), 0.0) {
    parsers.resize(expressions.size());
    for (std::size_t i = 0; i < expressions.size(); ++i) {
      mu::Parser& parser = parsers[i];
      try {
        for (std::size_t j = 0; j < x.size(); ++j) parser.DefineVar(fmt::format("x{}", j + 1), &x[j]);
        for (std::size_t j = 0; j < u.size(); ++j) parser.DefineVar(fmt::format("u{}", j + 1), &u[j]);
        parser.SetExpr(expressions[i]);
        parser.Eval();  // parses now, so a bad expression fails at load time
      } catch (const mu::Parser::exception_type& e) {
        std::string message = fmt::format("plant.rhs[{}] '{}': {}", i + 1, expressions[i], e.GetMsg());
        if (e.GetCode() == mu::ecUNASSIGNABLE_TOKEN)
          message += fmt::format(" (known symbols: {}; constants _pi, _e)", known_symbols(parser));
        throw InvalidArgument(message);
      }
    }
  }
};

ExpressionOdePlant::ExpressionOdePlant(std::vector<std::string> expressions, int action_dim,
                                       double dt, int substeps)
    : OdePlant(static_cast<int>(expressions.size()), action_dim, dt, substeps),
      expressions_(std::move(expressions)),
      evaluator_(std::make_unique<Evaluator>(expressions_, action_dim)) {}

ExpressionOdePlant::~ExpressionOdePlant() = default;

ExpressionOdePlant::ExpressionOdePlant(const ExpressionOdePlant& other)
    : OdePlant(other),
      expressions_(other.expressions_),
      evaluator_(std::make_unique<Evaluator>(expressions_, other.action_dim())) {}

std::unique_ptr<Plant> ExpressionOdePlant::clone() const {
  return std::make_unique<ExpressionOdePlant>(*this);
}

void ExpressionOdePlant::rhs(const Eigen::Ref<const Vector>& x, const Eigen::Ref<const Vector>& u,
                             Eigen::Ref<Vector> xdot) const {
  Evaluator& e = *evaluator_;
  for (Eigen::Index i = 0; i < x.size(); ++i) e.x[static_cast<std::size_t>(i)] = x[i];
  for (Eigen::Index i = 0; i < u.size(); ++i) e.u[static_cast<std::size_t>(i)] = u[i];
  for (std::size_t i = 0; i < e.parsers.size(); ++i) {
    xdot[static_cast<Eigen::Index>(i)] = e.parsers[i].Eval();
  }
}

}  // namespace dsrl::plant
