#include "dsrl/eval/record.h"

#include <fmt/format.h>

#include <algorithm>

#include "dsrl/core/error.h"

namespace dsrl::eval {

namespace {

template <class Json>
void put_rates(const Rates& r, Json& record) {
  record["ds_rate"] = r.ds_rate;
  record["ci95"] = {r.ci95.lo, r.ci95.hi};
  record["reach_rate"] = r.reach_rate;
  record["collision_rate"] = r.collision_rate;
  record["miss_rate"] = r.miss_rate;
  record["failure_rate"] = r.failure_rate;
}

double number(const nlohmann::json& record, const char* key, const std::string& source) {
  const auto it = record.find(key);
  if (it == record.end() || !it->is_number())
    throw ParseError(fmt::format("{}: '{}' is missing or not a number", source, key));
  return it->get<double>();
}

nlohmann::json optional_step(const std::optional<int>& k) {
  return k ? nlohmann::json(*k) : nlohmann::json(nullptr);
}

}  // namespace

Rates rates_of(const EvaluationResult& r) {
  return {r.ds_rate, r.ci, r.reach_rate, r.collision_rate, r.miss_rate, r.failure_rate};
}

void RateSpread::add(const Rates& r) {
  ++count;
  ds_sum += r.ds_rate;
  min = std::min(min, r.ds_rate);
  max = std::max(max, r.ds_rate);
  ci_lo_sum += r.ci95.lo;
  ci_hi_sum += r.ci95.hi;
}

void add_rates(const Rates& rates, nlohmann::json& record) { put_rates(rates, record); }
void add_rates(const Rates& rates, nlohmann::ordered_json& record) { put_rates(rates, record); }

Rates read_rates(const nlohmann::json& record, const std::string& source) {
  Rates r;
  r.ds_rate = number(record, "ds_rate", source);
  const auto ci = record.find("ci95");
  if (ci == record.end() || !ci->is_array() || ci->size() != 2 || !(*ci)[0].is_number() ||
      !(*ci)[1].is_number())
    throw ParseError(fmt::format("{}: 'ci95' must be [lo, hi]", source));
  r.ci95 = {(*ci)[0].get<double>(), (*ci)[1].get<double>()};
  r.reach_rate = number(record, "reach_rate", source);
  r.collision_rate = number(record, "collision_rate", source);
  r.miss_rate = number(record, "miss_rate", source);
  r.failure_rate = number(record, "failure_rate", source);
  return r;
}

int count_deadline_safe(const std::vector<env::EpisodeSummary>& episodes) {
  int safe = 0;
  for (const env::EpisodeSummary& e : episodes) safe += e.deadline_safe ? 1 : 0;
  return safe;
}

double deadline_safe_rate(const std::vector<env::EpisodeSummary>& episodes) {
  if (episodes.empty()) return 0.0;
  return static_cast<double>(count_deadline_safe(episodes)) / static_cast<double>(episodes.size());
}

nlohmann::json episode_json(const env::EpisodeSummary& s) {
  return {{"return", s.episode_return},
          {"deadline_safe", s.deadline_safe},
          {"reach_step", optional_step(s.reach_step)},
          {"collision_step", optional_step(s.collision_step)},
          {"failure_step", optional_step(s.failure_step)},
          {"steps", s.steps}};
}

std::string outcome_text(const env::EpisodeSummary& e, int deadline) {
  switch (classify(e)) {
    case Outcome::deadline_safe: return "deadline-safe";
    case Outcome::collision: return fmt::format("collision at step {}", *e.collision_step);
    case Outcome::failure: return fmt::format("failure at step {}", *e.failure_step);
    case Outcome::miss: break;
  }
  return e.steps == deadline ? "missed" : "undecided";
}

}  // namespace dsrl::eval
