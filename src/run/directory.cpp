#include "dsrl/run/directory.h"

#include <fmt/format.h>

#include <filesystem>

#include "dsrl/core/archive.h"
#include "dsrl/core/error.h"
#include "dsrl/core/output_directory.h"
#include "dsrl/task/registry.h"
#include "dsrl/task/toml.h"

namespace dsrl::run {

namespace fs = std::filesystem;

namespace {

// A stored config was resolved before it was written; one without a guide (DGPQ's, or a SAC run's
// from before guides existed) is unguided, not the default auto.
RunConfig stored_config_base() {
  RunConfig base;
  base.guide = "none";
  return base;
}

constexpr std::string_view kCheckpointMagic = "DSRLCKPT";
constexpr std::string_view kPolicyMagic = "DSRLPLCY";

bool is_builtin(const std::string& name) {
  try {
    task::builtin_task(name);
    return true;
  } catch (const InvalidArgument&) {
    return false;
  }
}

}  // namespace

RunDirectory::RunDirectory(std::string path) : path_(std::move(path)) {
  require(!path_.empty(), "a run directory must be given");
}

std::string RunDirectory::file(const char* name) const { return (fs::path(path_) / name).string(); }
std::string RunDirectory::config_path() const { return file("config.toml"); }
std::string RunDirectory::task_path() const { return file("task.toml"); }
std::string RunDirectory::progress_path() const { return file("progress.csv"); }
std::string RunDirectory::checkpoint_path() const { return file("checkpoint.dsrl"); }
std::string RunDirectory::policy_path() const { return file("policy.dsrl"); }
std::string RunDirectory::eval_path() const { return file("eval.json"); }
std::string RunDirectory::lock_path() const { return file(OutputDirectory::kLockName); }

bool RunDirectory::has_config() const { return fs::is_regular_file(config_path()); }
bool RunDirectory::has_checkpoint() const { return fs::is_regular_file(checkpoint_path()); }
bool RunDirectory::has_policy() const { return fs::is_regular_file(policy_path()); }
bool RunDirectory::has_eval() const { return fs::is_regular_file(eval_path()); }
bool RunDirectory::holds_run() const {
  for (const std::string& p :
       {config_path(), task_path(), progress_path(), checkpoint_path(), policy_path(), eval_path()})
    if (fs::exists(p)) return true;
  return false;
}

void RunDirectory::create() const {
  std::error_code ec;
  fs::create_directories(path_, ec);
  if (ec || !fs::is_directory(path_))
    throw Error(fmt::format("{}: cannot create the run directory ({})", path_, ec.message()));
}

void RunDirectory::write_config(const RunConfig& config) const {
  write_file_atomically(config_path(),
                        to_toml(config, fmt::format("dsrl train, fully resolved; train again with: "
                                                    "dsrl train --config {} --out DIR",
                                                    config_path())));
}

RunConfig RunDirectory::read_config() const {
  if (std::string problem = input_directory_problem(path_, "run directory"); !problem.empty())
    throw Error(problem);
  if (!has_config())
    throw Error(fmt::format("{}: no config.toml (is it a run directory of dsrl train?)", path_));
  return read_config_file(config_path(), stored_config_base());
}

void RunDirectory::write_task(const task::Task& task) const {
  write_file_atomically(task_path(), task::task_to_toml(task));
}

RunTask RunDirectory::read_task(const RunConfig& config,
                                const std::optional<std::string>& override_task) const {
  if (override_task) {
    RunTask out{task::load_task(*override_task), {}};
    out.notes.push_back(fmt::format("using --task {} instead of the run's task '{}'",
                                    *override_task, config.task));
    return out;
  }
  const bool have_copy = fs::is_regular_file(task_path());
  if (is_builtin(config.task)) {
    RunTask out{task::builtin_task(config.task), {}};
    if (have_copy && read_text_file(task_path()) != task::task_to_toml(out.task))
      out.notes.push_back(fmt::format(
          "the built-in task '{}' differs from the one this run was trained on ({})", config.task,
          task_path()));
    return out;
  }
  if (!have_copy)
    throw Error(fmt::format("{}: missing; the run cannot be used without its task", task_path()));
  const std::string copy = read_text_file(task_path());
  RunTask out{task::task_from_toml(copy, task_path()), {}};
  std::error_code ignored;
  if (fs::is_regular_file(config.task, ignored)) {
    try {
      if (task::task_to_toml(task::load_task(config.task)) != copy)
        out.notes.push_back(fmt::format(
            "task file {} has changed since training; using the run's copy {} (--task uses "
            "another)",
            config.task, task_path()));
    } catch (const Error&) {
      out.notes.push_back(fmt::format(
          "task file {} no longer loads; using the run's copy {}", config.task, task_path()));
    }
  }
  return out;
}

void RunDirectory::write_checkpoint(const RunConfig& config, const ArchiveWriter& run_state,
                                    const agent::Learner& learner) const {
  ArchiveWriter out;
  out.put_string(to_toml(config));
  out.put_archive(run_state);
  out.put_string(learner.algorithm());
  learner.save(out);
  write_archive_file(checkpoint_path(), kCheckpointMagic, kCheckpointVersion, out.bytes());
}

std::string RunDirectory::read_checkpoint(const RunConfig& config, agent::Learner& learner) const {
  if (!has_checkpoint())
    throw Error(fmt::format("{}: no checkpoint to resume from", checkpoint_path()));
  const std::string payload =
      read_archive_file(checkpoint_path(), kCheckpointMagic, kCheckpointVersion);
  ArchiveReader in(payload, checkpoint_path());
  const RunConfig stored = from_toml(in.get_string("config"), checkpoint_path(), stored_config_base());
  const std::vector<std::string> diffs = result_differences(stored, config);
  if (!diffs.empty())
    throw Error(fmt::format("{}: belongs to another run (checkpoint vs now: {})",
                            checkpoint_path(), fmt::join(diffs, "; ")));
  const std::string run_state(in.get_archive("run state"));
  const std::string algorithm = in.get_string("algorithm", 64);
  if (algorithm != learner.algorithm())
    in.fail("algorithm", fmt::format("is '{}', this run's learner is '{}'", algorithm,
                                     learner.algorithm()));
  learner.load(in);
  in.expect_done();
  return run_state;
}

PolicyInputMap PolicyInputMap::of(const env::Env& env) {
  const task::ObservationFeatures& f = env.task().features();
  return {f.angles, f.scale, env.observation_scale()};
}

void RunDirectory::write_policy(const RunConfig& config, const agent::Learner& learner) const {
  ArchiveWriter out;
  out.put_string(result_hash(config));
  out.put(learner.counters().steps);
  out.put(learner.counters().episodes);
  const PolicyInputMap inputs = PolicyInputMap::of(learner.environment());
  std::vector<std::int32_t> angles(inputs.angles.begin(), inputs.angles.end());
  out.put_array(angles);
  out.put<std::uint8_t>(inputs.scale ? 1 : 0);
  out.put_array(inputs.box.low().data(), static_cast<std::size_t>(inputs.box.dim()));
  out.put_array(inputs.box.high().data(), static_cast<std::size_t>(inputs.box.dim()));
  agent::write_policy(learner, out);
  write_archive_file(policy_path(), kPolicyMagic, kPolicyVersion, out.bytes());
}

namespace {

constexpr std::uint64_t kMaxStates = 1 << 16;

PolicyInputMap read_input_map(ArchiveReader& in) {
  const std::vector<std::int32_t> angles = in.get_vector<std::int32_t>("input angles", kMaxStates);
  const auto scale = in.get<std::uint8_t>("input scale");
  if (scale > 1) in.fail("input scale", "is neither 0 nor 1");
  const std::vector<double> low = in.get_vector<double>("input box", kMaxStates);
  Vector high(static_cast<Eigen::Index>(low.size()));
  in.get_array(high.data(), low.size(), "input box");
  for (std::int32_t a : angles)
    if (a < 0 || static_cast<std::size_t>(a) >= low.size())
      in.fail("input angles", fmt::format("names state {} of {}", a + 1, low.size()));
  try {
    Box box(Eigen::Map<const Vector>(low.data(), static_cast<Eigen::Index>(low.size())), high,
            "input box");
    if (box.dim() > 0 && (box.high() - box.low()).minCoeff() <= 0.0)
      in.fail("input box", "has a coordinate of zero width");
    return {std::vector<int>(angles.begin(), angles.end()), scale == 1, std::move(box)};
  } catch (const InvalidArgument& e) {
    in.fail("input box", e.what());
  }
}

PolicyHeader read_header(ArchiveReader& in, std::uint32_t version) {
  PolicyHeader h;
  h.config_hash = in.get_string("config hash", 64);
  h.steps = in.get<std::int64_t>("steps");
  h.episodes = in.get<std::int64_t>("episodes");
  if (h.steps < 0 || h.episodes < 0) in.fail("steps", "is negative");
  if (version >= 3) h.inputs = read_input_map(in);
  return h;
}

}  // namespace

PolicyHeader RunDirectory::read_policy_header() const {
  if (!has_policy())
    throw Error(fmt::format("{}: no policy (is '{}' a run directory of dsrl train?)",
                            policy_path(), path_));
  std::uint32_t version = 0;
  const std::string payload = read_archive_file(policy_path(), kPolicyMagic, kOldestPolicyVersion,
                                                kPolicyVersion, &version);
  ArchiveReader in(payload, policy_path());
  return read_header(in, version);
}

agent::PolicyModel RunDirectory::read_policy(PolicyHeader* header) const {
  if (!has_policy())
    throw Error(fmt::format("{}: no policy (is '{}' a run directory of dsrl train?)",
                            policy_path(), path_));
  std::uint32_t version = 0;
  const std::string payload = read_archive_file(policy_path(), kPolicyMagic, kOldestPolicyVersion,
                                                kPolicyVersion, &version);
  ArchiveReader in(payload, policy_path());
  const PolicyHeader h = read_header(in, version);
  agent::PolicyModel model = agent::read_policy(in);
  in.expect_done();
  if (header != nullptr) *header = h;
  return model;
}

void RunDirectory::write_eval(const nlohmann::json& record) const {
  write_file_atomically(eval_path(), record.dump(2) + "\n");
}

nlohmann::json RunDirectory::read_eval() const {
  if (!has_eval()) throw Error(fmt::format("{}: no evaluation yet", eval_path()));
  try {
    return nlohmann::json::parse(read_text_file(eval_path()));
  } catch (const nlohmann::json::exception&) {
    throw ParseError(fmt::format("{}: not valid JSON", eval_path()));
  }
}

}  // namespace dsrl::run
