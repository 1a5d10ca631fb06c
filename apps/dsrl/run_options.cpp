#include "run_options.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <type_traits>

#include "dsrl/core/error.h"
#include "dsrl/core/toml.h"

namespace dsrl::cli {

namespace {

template <class T>
struct unwrap {
  using type = T;
};
template <class T>
struct unwrap<std::optional<T>> {
  using type = T;
};

template <class T>
std::string default_text(const T& value) {
  if constexpr (std::is_same_v<T, std::string>) {
    return value.empty() ? "" : value;
  } else if constexpr (std::is_same_v<T, bool>) {
    return value ? "on" : "off";
  } else if constexpr (std::is_same_v<T, std::vector<int>> ||
                       std::is_same_v<T, std::vector<double>>) {
    return fmt::format("{}", fmt::join(value, ","));
  } else if constexpr (std::is_arithmetic_v<T>) {
    return fmt::format("{}", value);
  } else {
    return value ? fmt::format("{}", *value) : "";
  }
}

}  // namespace

RunConfigOptions::RunConfigOptions(CLI::App* command) {
  const run::RunConfig defaults;
  visit_fields(defaults, [&](const run::FieldInfo& f, const auto& value) {
    using T = typename unwrap<std::decay_t<decltype(value)>>::type;
    const std::string name(f.name);
    const std::string fallback = default_text(value);
    const std::string help =
        fallback.empty() ? std::string(f.help) : fmt::format("{} (default {})", f.help, fallback);
    CLI::Option* option = nullptr;
    if constexpr (std::is_same_v<T, bool>) {
      option = command->add_flag_function(
          fmt::format("--{0},!--no-{0}", name),
          [this, name](std::int64_t count) {
            texts_[name] = {count > 0 ? "on" : "off", count > 0 ? "true" : "false"};
          }, help);
    } else {
      option = command->add_option_function<std::string>(
          "--" + name,
          [this, name](const std::string& text) {
            if constexpr (std::is_same_v<T, std::string>) {
              texts_[name] = {text, toml_string(text)};
            } else if constexpr (std::is_same_v<T, std::vector<int>> ||
                                 std::is_same_v<T, std::vector<double>>) {
              texts_[name] = {text, fmt::format("[{}]", text)};
            } else {
              texts_[name] = {text, text};
            }
          },
          help);
    }
    options_[name] = option;
  });
}

bool RunConfigOptions::given(const std::string& name) const { return texts_.contains(name); }

run::RunConfig RunConfigOptions::apply(run::RunConfig base) const {
  for (const auto& [name, text] : texts_) {
    try {
      run::set_field(base, name, text.second);
    } catch (const Error&) {
      throw InvalidArgument(fmt::format("--{}: '{}' is not a valid value (see dsrl train --help)",
                                        name, text.first));
    }
  }
  return base;
}

}  // namespace dsrl::cli
