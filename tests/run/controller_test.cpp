// Controllers in closed loops: a run exported as ONNX and read back acts like the run itself
// (same outcome on every evaluation state), exports write the network and the verifier's files,
// and bad controller specifications, state selections and formats are one-line errors.

#include "dsrl/run/controller.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>

#include "dsrl/agent/sac_learner.h"
#include "dsrl/controller/sac_export.h"
#include "dsrl/core/archive.h"
#include "dsrl/core/error.h"
#include "dsrl/env/policy.h"
#include "dsrl/run/loaded_run.h"
#include "dsrl/run/export.h"
#include "dsrl/run/train.h"
#include "dsrl/task/registry.h"
#include "support/scratch.h"

namespace dsrl::run {
namespace {

namespace fs = std::filesystem;

// A tiny SAC run of the DC motor on rmdp observations (time, balance and reached flag as inputs).
std::string tiny_run() {
  static const std::string dir = [] {
    RunConfig c;
    c.task = "dcmotor";
    c.deadline = 15;
    c.reward = "ds";
    c.obs = "rmdp";
    c.hidden = {8, 8};
    c.batch = 32;
    c.steps = 300;
    c.learning_starts = 100;
    c.eval_every = 300;
    c.eval_points = 2;
    c.seed = 4;
    const std::string path = testing::make_temp_dir() + "/run";
    TrainOptions o;
    o.progress_line = 0;
    train(c, RunDirectory(path), o);
    return path;
  }();
  return dir;
}

eval::EvaluationConfig points(int n) {
  eval::EvaluationConfig c;
  c.points = n;
  c.seed = 7;
  c.keep_episodes = true;
  return c;
}

TEST(ExportRun, OnnxReadBackActsLikeTheRun) {
  const std::string run = tiny_run();
  const std::string out = testing::make_temp_dir() + "/policy.onnx";
  ExportOptions options;
  options.out = out;
  const ExportResult exported = export_run(run, options);
  // The network, POLAR's network beside it (which the system file names), POLAR's system,
  // specification and settings files, the text description.
  ASSERT_EQ(exported.files.size(), 6u);
  EXPECT_EQ(exported.files[0], out);
  for (const std::string& f : exported.files) EXPECT_TRUE(fs::exists(f)) << f;
  const fs::path folder = fs::path(out).parent_path();
  const nlohmann::json system = nlohmann::json::parse(read_text_file((folder / "policy.system.json").string()));
  EXPECT_EQ(system.at("neural_network"), "policy.polar.txt");
  EXPECT_TRUE(fs::exists(folder / "policy.polar.txt"));
  EXPECT_TRUE(fs::exists(folder / "policy.settings.json"));
  EXPECT_EQ(exported.metadata.observation, "rmdp");
  EXPECT_GT(exported.flops, 0.0);

  const RunEvaluation own = evaluate_run(run, points(200), false);
  ControllerSpec spec;
  spec.onnx = out;
  spec.task = RunDirectory(run).task_path();
  const Controller imported = open_controller(spec);
  EXPECT_EQ(imported.algorithm, "onnx");
  EXPECT_EQ(imported.env.deadline(), 15);
  EXPECT_EQ(imported.env.config().observation, env::ObservationKind::rmdp);
  const ControllerEvaluation theirs = evaluate_controller(imported, points(200));
  EXPECT_EQ(theirs.result.ds_rate, own.result.ds_rate);
  ASSERT_EQ(theirs.result.episodes.size(), own.result.episodes.size());
  for (std::size_t i = 0; i < own.result.episodes.size(); ++i) {
    const env::EpisodeSummary &a = own.result.episodes[i], &b = theirs.result.episodes[i];
    EXPECT_EQ(eval::classify(a), eval::classify(b)) << "state " << i;
    EXPECT_EQ(a.reach_step, b.reach_step) << "state " << i;
    EXPECT_NEAR(a.episode_return, b.episode_return, 1e-3 * (1.0 + std::abs(a.episode_return))) << "state " << i;
  }
  EXPECT_EQ(theirs.record.at("controller"), out);
  EXPECT_EQ(theirs.record.at("clip"), true);
}

TEST(ExportRun, WritesEveryFormatAndRejectsBadOptions) {
  const std::string run = tiny_run();
  const std::string dir = testing::make_temp_dir();
  for (ExportFormat f : {ExportFormat::polar, ExportFormat::verisig, ExportFormat::c}) {
    ExportOptions o;
    o.format = f;
    o.out = dir + "/motor_" + to_string(f) + (f == ExportFormat::c ? ".c" : ".txt");
    o.verifier_files = false;
    const ExportResult r = export_run(run, o);
    ASSERT_EQ(r.files.size(), f == ExportFormat::c ? 2u : 1u) << to_string(f);
    for (const std::string& file : r.files) EXPECT_GT(fs::file_size(file), 0u) << file;
  }
  EXPECT_EQ(parse_export_format("polar"), ExportFormat::polar);
  EXPECT_THROW(parse_export_format("nnet"), InvalidArgument);
  ExportOptions bad;
  bad.format = ExportFormat::c;
  bad.out = dir + "/2motor.c";  // not a C identifier, and no --name
  EXPECT_THROW(export_run(run, bad), InvalidArgument);
  bad.out = "";
  EXPECT_THROW(export_run(run, bad), InvalidArgument);
}

TEST(OpenController, RejectsContradictorySpecifications) {
  const std::string run = tiny_run();
  EXPECT_THROW(open_controller(ControllerSpec{}), InvalidArgument);
  ControllerSpec both;
  both.run = run;
  both.onnx = "x.onnx";
  EXPECT_THROW(open_controller(both), InvalidArgument);
  ControllerSpec observation;
  observation.run = run;
  observation.observation = "plain";
  EXPECT_THROW(open_controller(observation), InvalidArgument);

  const std::string out = testing::make_temp_dir() + "/p.onnx";
  ExportOptions options;
  options.out = out;
  options.verifier_files = false;
  export_run(run, options);
  ControllerSpec no_task;
  no_task.onnx = out;
  EXPECT_THROW(open_controller(no_task), InvalidArgument);
  ControllerSpec other_obs = no_task;
  other_obs.task = "dcmotor";
  other_obs.observation = "plain";  // the file says rmdp
  EXPECT_THROW(open_controller(other_obs), InvalidArgument);
  ControllerSpec other_deadline = no_task;
  other_deadline.task = "dcmotor";
  other_deadline.deadline = 20;  // rmdp encodes T = 15
  EXPECT_THROW(open_controller(other_deadline), InvalidArgument);
  ControllerSpec wrong_task = no_task;
  wrong_task.task = "pendulum";  // 2 states, the network takes dcmotor's 3 and more
  EXPECT_ANY_THROW(open_controller(wrong_task));
}

TEST(SelectStates, AllFailingAndIndices) {
  std::vector<env::EpisodeSummary> e(4);
  e[1].deadline_safe = true;
  e[1].reach_step = 3;
  EXPECT_EQ(select_states("all", e), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(select_states("failing", e), (std::vector<int>{0, 2, 3}));
  EXPECT_EQ(select_states("3,0", e), (std::vector<int>{3, 0}));
  for (const char* bad : {"4", "-1", "1,", "a", "1;2", ""}) EXPECT_THROW(select_states(bad, e), InvalidArgument) << bad;
}

TEST(TrajectoryText, HeaderNamesTheColumnsAndRowsCarryTheMarks) {
  const task::Task task = open_run(tiny_run()).env.task();  // dcmotor: 3 states, 1 input
  env::Trajectory t;
  t.states = {make_vector({0, 0, 0}), make_vector({1, 2, 3})};
  t.actions = {make_vector({0.5})};
  t.rewards = {-1.0};
  t.marks = {env::StateMarks{}, env::StateMarks{true, true, false}};
  const std::string text = trajectory_text(task, t);
  const std::string header = text.substr(0, text.find('\n'));
  EXPECT_EQ(header, "step          x1          x2          x3          u1      reward  marks");
  EXPECT_NE(text.find("  -\n"), std::string::npos) << text;
  EXPECT_NE(text.find("target,unsafe\n"), std::string::npos) << text;

  t.states.push_back(make_vector({std::numeric_limits<double>::infinity(), 0, 0}));
  t.actions.push_back(make_vector({0.0}));
  t.marks.push_back(env::StateMarks{false, false, true});
  const nlohmann::json j = trajectory_json(t);
  EXPECT_EQ(j.at("states").size(), 2u);  // the infinite state is left out
  EXPECT_EQ(j.at("diverged_at_step"), 2);
  EXPECT_EQ(j.at("actions").size(), 2u);
  EXPECT_EQ(j.at("in_target"), (nlohmann::json{false, true}));
}


// ---- a run's controller is the same function on any task ------------------------------------------

// The run's task file with only its initial box narrowed.
std::string narrowed_task(const std::string& run, const std::string& low, const std::string& high) {
  std::string text = read_text_file(RunDirectory(run).task_path());
  const std::size_t at = text.find("[initial]\nlow = ");
  EXPECT_NE(at, std::string::npos) << text;
  const std::size_t end = text.find("\n", text.find("\nhigh = ", at) + 1);
  text.replace(at, end - at, "[initial]\nlow = " + low + "\nhigh = " + high);
  const std::string path = testing::make_temp_dir() + "/narrow.toml";
  write_file_atomically(path, text);
  return path;
}

std::vector<env::Trajectory> from_state(const LoadedRun& run, const Vector& s0) {
  return trajectories_of(run.env, run.policy.factory, {s0}, {0});
}

TEST(OpenRun, AnotherTaskChangesTheInitialStatesNotTheController) {
  const std::string run = tiny_run();
  const std::string other = narrowed_task(run, "[1.0, -0.2, -2.0]", "[2.0, 0.2, 2.0]");
  const LoadedRun own = open_run(run);
  const LoadedRun moved = open_run(run, other);
  // The narrowed task scales by another box of its own; the run keeps the box it was trained with.
  ASSERT_NE(moved.env.task().observation_box().low(), own.env.task().observation_box().low());
  EXPECT_EQ(moved.env.task().initial().low(), make_vector({1.0, -0.2, -2.0}));
  EXPECT_EQ(moved.env.observation_scale().low(), own.env.task().observation_box().low());
  EXPECT_EQ(moved.env.observation_scale().high(), own.env.task().observation_box().high());

  // The same closed loop from a state of the narrowed box, step by step.
  const Vector s0 = make_vector({1.5, 0.1, -1.0});
  const env::Trajectory a = from_state(own, s0).front(), b = from_state(moved, s0).front();
  ASSERT_EQ(a.actions.size(), b.actions.size());
  for (std::size_t k = 0; k < a.actions.size(); ++k) {
    EXPECT_EQ(a.actions[k], b.actions[k]) << "step " << k;
    EXPECT_EQ(a.states[k], b.states[k]) << "step " << k;
  }

  // The ONNX export (the state unscaled) acts on the narrowed task as the run does.
  const std::string onnx = testing::make_temp_dir() + "/p.onnx";
  ExportOptions options;
  options.out = onnx;
  options.verifier_files = false;
  export_run(run, options);
  ControllerSpec spec;
  spec.onnx = onnx;
  spec.task = other;
  const Controller imported = open_controller(spec);
  const env::Trajectory c =
      trajectories_of(imported.env, imported.policy, {s0}, {0}).front();
  ASSERT_FALSE(c.actions.empty());
  EXPECT_NEAR(c.actions[0][0], a.actions[0][0], 1e-4 * (1.0 + std::abs(a.actions[0][0])));

  // What certify and falsify bound: the folded network is the same on either task.
  const controller::Network n_own =
      controller::export_sac_policy(own.policy.sac->actor, own.env).network;
  const controller::Network n_moved =
      controller::export_sac_policy(moved.policy.sac->actor, moved.env).network;
  ASSERT_EQ(n_own.layers().size(), n_moved.layers().size());
  for (std::size_t i = 0; i < n_own.layers().size(); ++i) {
    EXPECT_EQ(n_own.layers()[i].weight, n_moved.layers()[i].weight) << "layer " << i;
    EXPECT_EQ(n_own.layers()[i].bias, n_moved.layers()[i].bias) << "layer " << i;
  }
}

TEST(OpenRun, OlderPolicyFilesAreScaledByTheRunsOwnTask) {
  const std::string run = testing::make_temp_dir() + "/old";
  fs::copy(tiny_run(), run, fs::copy_options::recursive);
  const RunDirectory dir(run);
  // A version-2 file: the same policy without the input map.
  const std::string payload = read_archive_file(dir.policy_path(), "DSRLPLCY", kPolicyVersion);
  ArchiveReader in(payload, dir.policy_path());
  in.get_string("config hash", 64);
  in.get<std::int64_t>("steps");
  in.get<std::int64_t>("episodes");
  const std::size_t header_end = payload.size() - in.remaining();
  in.get_vector<std::int32_t>("angles", 64);
  in.get<std::uint8_t>("scale");
  in.get_vector<double>("low", 64);
  in.get_vector<double>("high", 64);
  const std::size_t map_end = payload.size() - in.remaining();
  write_archive_file(dir.policy_path(), "DSRLPLCY", 2,
                     payload.substr(0, header_end) + payload.substr(map_end));
  EXPECT_FALSE(dir.read_policy_header().inputs.has_value());

  const std::string other = narrowed_task(run, "[1.0, -0.2, -2.0]", "[2.0, 0.2, 2.0]");
  const LoadedRun moved = open_run(run, other);
  const LoadedRun own = open_run(tiny_run());
  EXPECT_EQ(moved.env.observation_scale().low(), own.env.task().observation_box().low());
  bool noted = false;
  for (const std::string& note : moved.notes) noted |= note.find("older than input maps") != std::string::npos;
  EXPECT_TRUE(noted);
  const Vector s0 = make_vector({1.5, 0.1, -1.0});
  EXPECT_EQ(from_state(moved, s0).front().actions, from_state(own, s0).front().actions);
}

TEST(OpenRun, ATaskThatObservesOtherAnglesIsRefused) {
  const std::string run = tiny_run();
  std::string text = read_text_file(RunDirectory(run).task_path());
  const std::string path = testing::make_temp_dir() + "/angles.toml";
  const std::size_t at = text.find("[observation]");
  if (at == std::string::npos) {
    text += "\n[observation]\nangles = [1]\n";
  } else {
    text.insert(text.find('\n', at) + 1, "angles = [1]\n");
  }
  write_file_atomically(path, text);
  try {
    open_run(run, path);
    ADD_FAILURE() << "a task with other angles was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("angles"), std::string::npos) << e.what();
  }
}

TEST(OpenController, APolicyObjectGetsItsEnvironment) {
  int made = 0;
  const task::Task dcmotor = task::builtin_task("dcmotor");
  ControllerSpec spec;
  spec.task = "dcmotor";
  spec.deadline = 12;
  spec.observation = "time";
  spec.reward_parameters.reach_reward = 7.0;
  spec.policy_name = "policy zero";
  spec.policy = [&made, &dcmotor]() -> std::unique_ptr<env::Policy> {
    ++made;
    return std::make_unique<env::ZeroPolicy>(dcmotor.actions());
  };
  const Controller c = open_controller(spec);
  EXPECT_EQ(c.env.task().name(), "dcmotor");
  EXPECT_EQ(c.env.deadline(), 12);
  EXPECT_EQ(c.env.config().observation, env::ObservationKind::time);
  EXPECT_EQ(c.env.config().reward, reward::parse_reward_kind(RunConfig{}.reward));
  EXPECT_EQ(c.env.config().reward_parameters.reach_reward, 7.0);
  EXPECT_EQ(c.description, "policy zero");
  EXPECT_FALSE(c.network.has_value());
  EXPECT_EQ(made, 0);
  EXPECT_NE(c.policy(), nullptr);
  EXPECT_EQ(made, 1);
  // Without the observation, train's default.
  spec.observation.reset();
  EXPECT_EQ(env::to_string(open_controller(spec).env.config().observation), RunConfig{}.obs);
  spec.task.reset();
  EXPECT_THROW(open_controller(spec), InvalidArgument);
}

}  // namespace
}  // namespace dsrl::run
