// Task-file expressions in C, written from muparser's byte code (its reverse Polish program after
// its optimiser): every token becomes one C statement over the same operands, so constants folded
// by muparser stay folded, x*c + d stays one multiply-add pair, x^2..x^4 stay products, and every
// other power stays pow().

#include <fmt/format.h>
#include <muParser.h>

#include <cctype>
#include <cmath>
#include <map>
#include <vector>

#include "dsrl/core/error.h"
#include "dsrl/plant/expression_c.h"

namespace dsrl::plant {

namespace {

std::string literal(double v) {
  if (std::isnan(v)) return "NAN";
  if (std::isinf(v)) return v > 0 ? "HUGE_VAL" : "(-HUGE_VAL)";
  std::string text = fmt::format("{:.17g}", v);
  if (text.find_first_of(".en") == std::string::npos) text += ".0";
  return v < 0 || std::signbit(v) ? "(" + text + ")" : text;
}

bool is_identifier(std::string_view name) {
  if (name.empty() || std::isdigit(static_cast<unsigned char>(name[0]))) return false;
  for (char c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  }
  return true;
}

// The text as a C comment's content (no comment end inside).
std::string text_comment(const std::string& text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    out += text[i];
    if (text[i] == '*' && i + 1 < text.size() && text[i + 1] == '/') out += ' ';
  }
  return out;
}

// Writes the statements of one function: a temporary per operation.
class Writer {
 public:
  Writer(std::string& body, std::string_view what, const std::string& text)
      : body_(body), what_(what), text_(text) {}

  // A new temporary holding `value`.
  std::string emit(const std::string& value) {
    const std::string name = fmt::format("t{}", count_++);
    body_ += fmt::format("  const double {} = {};\n", name, value);
    return name;
  }

  // muparser's built-in function `name` (MathImpl in muParserTemplateMagic.h) on operands `a`.
  std::string function(const std::string& name, const std::vector<std::string>& a) {
    // The functions of one or two arguments, as C expressions of {0} (and {1}).
    static const std::map<std::string, std::pair<std::size_t, std::string>> fixed = {
        {"sin", {1, "sin({0})"}},     {"cos", {1, "cos({0})"}},     {"tan", {1, "tan({0})"}},
        {"asin", {1, "asin({0})"}},   {"acos", {1, "acos({0})"}},   {"atan", {1, "atan({0})"}},
        {"sinh", {1, "sinh({0})"}},   {"cosh", {1, "cosh({0})"}},   {"tanh", {1, "tanh({0})"}},
        {"log10", {1, "log10({0})"}}, {"exp", {1, "exp({0})"}},     {"sqrt", {1, "sqrt({0})"}},
        {"log", {1, "log({0})"}},     {"ln", {1, "log({0})"}},      {"log2", {1, "log({0}) / log(2.0)"}},
        {"atan2", {2, "atan2({0}, {1})"}},
        {"asinh", {1, "log({0} + sqrt({0} * {0} + 1.0))"}},
        {"acosh", {1, "log({0} + sqrt({0} * {0} - 1.0))"}},
        {"atanh", {1, "0.5 * log((1.0 + {0}) / (1.0 - {0}))"}},
        {"abs", {1, "{0} >= 0.0 ? {0} : -{0}"}},
        {"rint", {1, "floor({0} + 0.5)"}},
        {"sign", {1, "{0} < 0.0 ? -1.0 : ({0} > 0.0 ? 1.0 : 0.0)"}},
    };
    if (const auto found = fixed.find(name); found != fixed.end()) {
      require(a.size() == found->second.first, "{}: expr '{}': function '{}' with {} arguments has no C translation",
              what_, text_, name, a.size());
      return emit(a.size() == 1 ? fmt::format(fmt::runtime(found->second.second), a[0])
                                : fmt::format(fmt::runtime(found->second.second), a[0], a[1]));
    }
    if (name == "sum" || name == "avg") {
      std::string sum = emit(fmt::format("0.0 + {}", a.at(0)));
      for (std::size_t i = 1; i < a.size(); ++i) sum = emit(fmt::format("{} + {}", sum, a[i]));
      return name == "sum" ? sum : emit(fmt::format("{} / {}", sum, literal(static_cast<double>(a.size()))));
    }
    if (name == "min" || name == "max") {
      // std::min(m, a) is (a < m ? a : m), std::max(m, a) is (m < a ? a : m), from the first.
      std::string m = a.at(0);
      for (const std::string& v : a) {
        m = emit(name == "min" ? fmt::format("{1} < {0} ? {1} : {0}", m, v)
                               : fmt::format("{0} < {1} ? {1} : {0}", m, v));
      }
      return m;
    }
    throw InvalidArgument(fmt::format("{}: expr '{}': function '{}' has no C translation in dsrl", what_,
                                      text_, name));
  }

 private:
  std::string& body_;
  std::string_view what_;
  const std::string& text_;
  int count_ = 0;
};

}  // namespace

std::string expression_to_c(const std::string& text, int state_dim, int action_dim,
                            std::string_view function_name, std::string_view what) {
  require(is_identifier(function_name), "{}: '{}' is not a C identifier", what, function_name);
  require(state_dim >= 1 && action_dim >= 0, "{}: a state of {} entries and {} inputs", what, state_dim,
          action_dim);
  std::vector<double> x(static_cast<std::size_t>(state_dim), 0.0), u(static_cast<std::size_t>(action_dim), 0.0);
  mu::Parser parser;
  int results = 0;
  try {
    for (std::size_t j = 0; j < x.size(); ++j) parser.DefineVar(fmt::format("x{}", j + 1), &x[j]);
    for (std::size_t j = 0; j < u.size(); ++j) parser.DefineVar(fmt::format("u{}", j + 1), &u[j]);
    parser.SetExpr(text);
    parser.Eval(results);
  } catch (const mu::Parser::exception_type& e) {
    throw InvalidArgument(fmt::format("{}: expr '{}': {}", what, text, e.GetMsg()));
  }
  require(results == 1, "{}: expr '{}' gives {} values; C needs one expression", what, text, results);

  std::map<const void*, std::string> functions;
  for (const auto& [name, callback] : parser.GetFunDef()) functions[callback.GetAddr()] = name;

  std::string body;
  Writer w(body, what, text);
  std::vector<std::string> stack;
  struct Branch {
    std::string condition, then_value;
  };
  std::vector<Branch> branches;
  auto pop = [&]() {
    DSRL_ASSERT(!stack.empty());
    std::string top = std::move(stack.back());
    stack.pop_back();
    return top;
  };
  auto variable = [&](const double* p) -> std::string {
    if (p >= x.data() && p < x.data() + x.size()) return fmt::format("x[{}]", p - x.data());
    if (!u.empty() && p >= u.data() && p < u.data() + u.size()) return fmt::format("u[{}]", p - u.data());
    throw InvalidArgument(fmt::format("{}: expr '{}': a variable dsrl did not define", what, text));
  };
  auto refuse = [&](const char* construct) {
    throw InvalidArgument(fmt::format("{}: expr '{}': {} has no C translation in dsrl", what, text, construct));
  };

  const mu::ParserByteCode& code = parser.GetByteCode();
  const mu::SToken* tokens = code.GetBase();
  for (std::size_t k = 0; k < code.GetSize(); ++k) {
    const mu::SToken& tok = tokens[k];
    if (tok.Cmd == mu::cmEND) break;
    switch (tok.Cmd) {
      case mu::cmVAR: stack.push_back(variable(tok.Val.ptr)); break;
      case mu::cmVAL: stack.push_back(literal(tok.Val.data2)); break;
      case mu::cmVARMUL: {
        const std::string v = variable(tok.Val.ptr);
        stack.push_back(w.emit(fmt::format("{} * {} + {}", v, literal(tok.Val.data), literal(tok.Val.data2))));
        break;
      }
      case mu::cmVARPOW2:
      case mu::cmVARPOW3:
      case mu::cmVARPOW4: {
        const std::string v = variable(tok.Val.ptr);
        std::string product = v;
        const int power = tok.Cmd == mu::cmVARPOW2 ? 2 : tok.Cmd == mu::cmVARPOW3 ? 3 : 4;
        for (int i = 1; i < power; ++i) product += " * " + v;
        stack.push_back(w.emit(product));
        break;
      }
      case mu::cmLE:
      case mu::cmGE:
      case mu::cmNEQ:
      case mu::cmEQ:
      case mu::cmLT:
      case mu::cmGT:
      case mu::cmADD:
      case mu::cmSUB:
      case mu::cmMUL:
      case mu::cmDIV:
      case mu::cmPOW:
      case mu::cmLAND:
      case mu::cmLOR: {
        const std::string b = pop(), a = pop();
        std::string value;
        switch (tok.Cmd) {
          case mu::cmLE: value = fmt::format("{} <= {} ? 1.0 : 0.0", a, b); break;
          case mu::cmGE: value = fmt::format("{} >= {} ? 1.0 : 0.0", a, b); break;
          case mu::cmNEQ: value = fmt::format("{} != {} ? 1.0 : 0.0", a, b); break;
          case mu::cmEQ: value = fmt::format("{} == {} ? 1.0 : 0.0", a, b); break;
          case mu::cmLT: value = fmt::format("{} < {} ? 1.0 : 0.0", a, b); break;
          case mu::cmGT: value = fmt::format("{} > {} ? 1.0 : 0.0", a, b); break;
          case mu::cmADD: value = fmt::format("{} + {}", a, b); break;
          case mu::cmSUB: value = fmt::format("{} - {}", a, b); break;
          case mu::cmMUL: value = fmt::format("{} * {}", a, b); break;
          case mu::cmDIV: value = fmt::format("{} / {}", a, b); break;
          case mu::cmPOW: value = fmt::format("pow({}, {})", a, b); break;
          // C++'s double-to-bool, as muparser applies it: anything but 0 (NaN too) is true.
          case mu::cmLAND: value = fmt::format("({} != 0.0 && {} != 0.0) ? 1.0 : 0.0", a, b); break;
          default: value = fmt::format("({} != 0.0 || {} != 0.0) ? 1.0 : 0.0", a, b); break;
        }
        stack.push_back(w.emit(value));
        break;
      }
      // muparser jumps over the branch not taken; both branches are pure here, so C evaluates
      // both and selects (a condition equal to 0 takes the else branch, NaN the then branch).
      case mu::cmIF: branches.push_back(Branch{pop(), {}}); break;
      case mu::cmELSE:
        DSRL_ASSERT(!branches.empty());
        branches.back().then_value = pop();
        break;
      case mu::cmENDIF: {
        DSRL_ASSERT(!branches.empty());
        const std::string otherwise = pop();
        const Branch branch = branches.back();
        branches.pop_back();
        stack.push_back(w.emit(fmt::format("{} != 0.0 ? {} : {}", branch.condition, branch.then_value, otherwise)));
        break;
      }
      case mu::cmFUNC: {
        if (tok.Fun.cb._pUserData != nullptr) refuse("a function with user data");
        const int argc = tok.Fun.argc >= 0 ? tok.Fun.argc : -tok.Fun.argc;
        std::vector<std::string> args(static_cast<std::size_t>(argc));
        for (int i = argc - 1; i >= 0; --i) args[static_cast<std::size_t>(i)] = pop();
        const auto found = functions.find(reinterpret_cast<const void*>(tok.Fun.cb._pRawFun));
        if (found != functions.end()) {
          stack.push_back(w.function(found->second, args));
        } else if (tok.Fun.argc == 1) {
          // The sign operators are infix operators, not in the function table: told apart by
          // what they do.
          const double probe = tok.Fun.cb.call_fun<1>(2.0);
          if (probe == -2.0) {
            stack.push_back(w.emit("-" + args[0]));
          } else if (probe == 2.0) {
            stack.push_back(args[0]);
          } else {
            refuse("an operator dsrl does not know");
          }
        } else {
          refuse("an operator dsrl does not know");
        }
        break;
      }
      default: refuse("this construct (strings, bulk functions or user operators)");
    }
  }
  DSRL_ASSERT(stack.size() == 1 && branches.empty());
  const std::string signature =
      action_dim > 0 ? fmt::format("const double x[{}], const double u[{}]", state_dim, action_dim)
                     : fmt::format("const double x[{}]", state_dim);
  std::string unused;
  if (body.find("x[") == std::string::npos && stack.back().find("x[") == std::string::npos) unused += "  (void)x;\n";
  if (action_dim > 0 && body.find("u[") == std::string::npos && stack.back().find("u[") == std::string::npos)
    unused += "  (void)u;\n";
  return fmt::format("/* {} */\nstatic double {}({}) {{\n{}{}  return {};\n}}\n", text_comment(text), function_name,
                     signature, unused, body, stack.back());
}

}  // namespace dsrl::plant
