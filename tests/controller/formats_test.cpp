#include "dsrl/controller/formats.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <limits>

#include "dsrl/controller/verifier.h"
#include "dsrl/core/error.h"
#include "support.h"

namespace dsrl::controller {
namespace {

using env::ObservationKind;
using testing::make_env;
using testing::TempDir;

Activation activation_named(const std::string& name) {
  if (name == "ReLU") return Activation::relu;
  if (name == "tanh" || name == "Tanh") return Activation::tanh;
  if (name == "sigmoid" || name == "Sigmoid") return Activation::sigmoid;
  if (name == "Affine" || name == "Linear") return Activation::identity;
  throw std::runtime_error("unknown activation " + name);
}

// POLAR's format read as POLAR reads it: one value per line; output = scale * (y - offset).
Network read_polar(const std::string& text) {
  std::istringstream in(text);
  auto next = [&] {
    std::string line;
    if (!std::getline(in, line)) throw std::runtime_error("POLAR file ends early");
    return line;
  };
  const int inputs = std::stoi(next()), outputs = std::stoi(next()), hidden = std::stoi(next());
  std::vector<int> sizes{inputs};
  for (int l = 0; l < hidden; ++l) sizes.push_back(std::stoi(next()));
  sizes.push_back(outputs);
  std::vector<Activation> activations;
  for (int l = 0; l <= hidden; ++l) activations.push_back(activation_named(next()));
  std::vector<Layer> layers;
  for (int l = 0; l <= hidden; ++l) {
    Layer layer{Matrix(sizes[l + 1], sizes[l]), Vector(sizes[l + 1]), activations[l]};
    for (int i = 0; i < sizes[l + 1]; ++i) {
      for (int j = 0; j < sizes[l]; ++j) layer.weight(i, j) = std::stod(next());
      layer.bias[i] = std::stod(next());
    }
    layers.push_back(std::move(layer));
  }
  const double offset = std::stod(next()), scale = std::stod(next());
  std::string rest;
  EXPECT_FALSE(std::getline(in, rest) && !rest.empty()) << "text after the scale line";
  return Network(std::move(layers), Vector::Constant(outputs, scale), Vector::Constant(outputs, -scale * offset));
}

std::vector<double> numbers_in_brackets(const std::string& line) {
  const std::size_t open = line.find('['), close = line.find(']');
  std::istringstream in(line.substr(open + 1, close - open - 1));
  std::vector<double> values;
  for (std::string item; std::getline(in, item, ',');) values.push_back(std::stod(item));
  return values;
}

// The Verisig YAML layout as CORA's readYMLNetwork walks it: the activations on line 1,
// "offsets:" on line 2, one bias list per layer, "weights:", then per layer "k:" and its rows.
Network read_verisig_yaml(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  EXPECT_EQ(lines.at(0).rfind("activations: {", 0), 0u);
  std::vector<Activation> activations;
  {
    std::string list = lines[0].substr(lines[0].find('{') + 1);
    list.pop_back();  // '}'
    std::istringstream items(list);
    for (std::string item; std::getline(items, item, ',');) {
      std::string name = item.substr(item.find(':') + 2);
      activations.push_back(activation_named(name));
    }
  }
  EXPECT_EQ(lines.at(1), "offsets:");
  const std::size_t count = activations.size();
  std::vector<Layer> layers(count);
  for (std::size_t l = 0; l < count; ++l) {
    EXPECT_EQ(lines.at(2 + l).rfind(fmt::format("  {}: [", l + 1), 0), 0u);
    const std::vector<double> b = numbers_in_brackets(lines[2 + l]);
    layers[l].bias = Eigen::Map<const Vector>(b.data(), static_cast<Eigen::Index>(b.size()));
    layers[l].activation = activations[l];
  }
  EXPECT_EQ(lines.at(2 + count), "weights:");
  std::size_t k = 3 + count;
  for (std::size_t l = 0; l < count; ++l) {
    EXPECT_EQ(lines.at(k++), fmt::format("  {}:", l + 1));
    std::vector<std::vector<double>> rows;
    while (k < lines.size() && lines[k].rfind("  - [", 0) == 0) rows.push_back(numbers_in_brackets(lines[k++]));
    layers[l].weight = Matrix(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(rows.front().size()));
    for (std::size_t i = 0; i < rows.size(); ++i) {
      for (std::size_t j = 0; j < rows[i].size(); ++j) layers[l].weight(i, j) = rows[i][j];
    }
  }
  EXPECT_EQ(k, lines.size());
  return Network(std::move(layers));
}

double worst_on_random_inputs(const Network& a, const Network& b, double range) {
  Rng rng(13);
  double worst = 0.0;
  for (int k = 0; k < 2000; ++k) {
    Vector x(a.input_size());
    for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = rng.uniform(-range, range);
    worst = std::max(worst, (a.evaluate(x) - b.evaluate(x)).cwiseAbs().maxCoeff());
  }
  return worst;
}

// A network whose output map differs per output, which POLAR's scalar offset and scale cannot hold.
Network uneven_box_network() {
  const nn::Mlp<float> mlp = testing::random_actor(3, 1, {16}, 4);
  std::vector<Layer> layers = Network::from_mlp(mlp).layers();
  layers.back().activation = Activation::tanh;
  return Network(layers, make_vector({1.5, 0.25}), make_vector({-0.5, 2}));
}

TEST(PolarFormat, ParsesBackToTheSameController) {
  const env::Env env = make_env("attitude", ObservationKind::plain);
  const ExportedPolicy policy =
      export_sac_policy(testing::random_actor(6, 3, {32, 32}, 8), env);
  const std::string text = to_polar(policy.network);
  // The box [-2, 2]^3 is uniform: offset 0, scale 2 and no extra layer.
  EXPECT_EQ(text.substr(0, text.find("ReLU")), "6\n3\n2\n32\n32\n");
  EXPECT_TRUE(text.ends_with("\n0\n2\n")) << text.substr(text.size() - 20);
  const Network back = read_polar(text);
  EXPECT_EQ(back.num_layers(), 3);
  EXPECT_LT(worst_on_random_inputs(back, policy.network, 3.0), 1e-12);

  const Network uneven = uneven_box_network();
  const Network uneven_back = read_polar(to_polar(uneven));
  EXPECT_EQ(uneven_back.num_layers(), 3);  // the output map became an Affine layer
  EXPECT_EQ(uneven_back.layer(2).activation, Activation::identity);
  EXPECT_LT(worst_on_random_inputs(uneven_back, uneven, 3.0), 1e-12);
}

TEST(VerisigYaml, ParsesBackToTheSameController) {
  const env::Env env = make_env("dcmotor", ObservationKind::time);
  const ExportedPolicy policy = export_sac_policy(testing::random_actor(4, 1, {16, 8}, 9), env);
  const std::string text = to_verisig_yaml(policy.network);
  EXPECT_EQ(text.substr(0, text.find('\n')), "activations: {1: ReLU, 2: ReLU, 3: Tanh, 4: Linear}");
  const Network back = read_verisig_yaml(text);
  EXPECT_LT(worst_on_random_inputs(back, policy.network, 5.0), 1e-12);
  const Network uneven = uneven_box_network();
  EXPECT_LT(worst_on_random_inputs(read_verisig_yaml(to_verisig_yaml(uneven)), uneven, 3.0), 1e-12);
}

// --- C export ---------------------------------------------------------------------------------

class CExportTest : public ::testing::TestWithParam<std::pair<const char*, ObservationKind>> {};

TEST_P(CExportTest, CompiledCodeGivesThePolicysActions) {
  const env::Env env = make_env(GetParam().first, GetParam().second);
  const nn::Mlp<float> actor = testing::random_actor(env.observation_dim(), env.action_dim(), {64, 64}, 31);
  const ExportedPolicy policy = export_sac_policy(actor, env);
  TempDir dir;
  const CExport code = to_c(policy, env.task(), "policy");
  EXPECT_EQ(code.flops, policy.network.flops());
  EXPECT_NE(code.header.find(fmt::format("{:.0f} floating-point operations per call", code.flops)), std::string::npos);
  write_c(code, dir.path().string());
  testing::write_text(dir.file("main.c"), testing::kActHarness);
  const std::string program = testing::compile(dir, {dir.file("main.c"), dir.file("policy.c")}, "act");

  testing::ReferencePolicy reference(actor, env);
  Rng rng(3);
  std::string input;
  std::vector<Vector> expected;
  for (int k = 0; k < 10000; ++k) {
    const testing::ObservationPair o = testing::random_observation(env, rng);
    for (Eigen::Index i = 0; i < o.raw.size(); ++i) input += fmt::format("{:.9g} ", static_cast<float>(o.raw[i]));
    input += "\n";
    // The C code sees the observation rounded to float, and so does the reference here.
    Vector rounded = o.dsrl;
    for (int i = 0; i < env.task().state_dim(); ++i) {
      const Box& box = env.task().observation_box();
      rounded[i] = (static_cast<float>(o.raw[i]) - box.center()[i]) / box.half_width()[i];
    }
    for (Eigen::Index i = env.task().state_dim(); i < o.raw.size(); ++i) rounded[i] = static_cast<float>(o.raw[i]);
    expected.push_back(reference(rounded));
  }
  testing::write_text(dir.file("obs.txt"), input);
  ASSERT_EQ(testing::run("'" + program + "' < '" + dir.file("obs.txt") + "'", dir.file("act.txt")), 0);
  const std::vector<double> actions = testing::read_numbers(dir.file("act.txt"));
  ASSERT_EQ(actions.size(), expected.size() * env.action_dim());
  double worst = 0.0;
  for (std::size_t k = 0; k < expected.size(); ++k) {
    for (int i = 0; i < env.action_dim(); ++i) {
      worst = std::max(worst, std::abs(actions[k * env.action_dim() + i] - expected[k][i]));
    }
  }
  EXPECT_LT(worst, 1e-5);
}

INSTANTIATE_TEST_SUITE_P(Tasks, CExportTest,
                         ::testing::Values(std::pair{"dcmotor", ObservationKind::plain},
                                           std::pair{"dcmotor", ObservationKind::rmdp_compact},
                                           std::pair{"attitude", ObservationKind::plain},
                                           std::pair{"attitude", ObservationKind::time}));

TEST(CExport, ActUsesOnlyTanhfAndExpfFromLibm) {
  TempDir dir;
  const Network net({Layer{Matrix::Ones(4, 3), Vector::Zero(4), Activation::sigmoid},
                     Layer{Matrix::Ones(2, 4), Vector::Zero(2), Activation::tanh}},
                    make_vector({2, 2}), make_vector({0, 1}));
  write_c(to_c(net, "ctrl"), dir.path().string());
  const std::string log = dir.file("cc.log");
  ASSERT_EQ(testing::run("cc -std=c99 -O2 -Wall -Wextra -pedantic -Werror -c '" + dir.file("ctrl.c") +
                             "' -o '" + dir.file("ctrl.o") + "'", log), 0) << testing::read_text(log);
  ASSERT_EQ(testing::run("nm -u '" + dir.file("ctrl.o") + "'", dir.file("nm.txt")), 0);
  std::istringstream in(testing::read_text(dir.file("nm.txt")));
  std::vector<std::string> undefined;
  for (std::string kind, symbol; in >> kind >> symbol;) undefined.push_back(symbol);
  std::sort(undefined.begin(), undefined.end());
  EXPECT_EQ(undefined, (std::vector<std::string>{"expf", "tanhf"}));
  // Weights are static const and nothing else is global: the only exported symbol is ctrl_act.
  ASSERT_EQ(testing::run("nm -g --defined-only '" + dir.file("ctrl.o") + "'", dir.file("defined.txt")), 0);
  const std::string defined = testing::read_text(dir.file("defined.txt"));
  EXPECT_NE(defined.find(" T ctrl_act"), std::string::npos) << defined;
  EXPECT_EQ(std::count(defined.begin(), defined.end(), '\n'), 1) << defined;
  EXPECT_THROW(to_c(net, "2fast"), InvalidArgument);
  EXPECT_THROW(to_c(net, "my-controller"), InvalidArgument);
}

// A 1-D integrator (x' = u, dt = 1): episodes driven towards the target reach it at varied steps,
// so the balance is paid in, paid back and the reached flag set.
task::Task integrator() {
  task::TaskDefinition d;
  d.name = "integrator";
  d.plant = std::make_unique<plant::LinearPlant>(Matrix::Zero(1, 1), Matrix::Ones(1, 1), 1.0,
                                                 plant::LinearPlant::Time::continuous);
  d.actions = task::ActionSpace::box(make_vector({-1}), make_vector({1}));
  d.initial = Box(make_vector({0}), make_vector({10}));
  d.target = Region(Ball(make_vector({0}), 0.5));
  d.deadline = 12;
  return task::Task(std::move(d));
}

task::Task box_target_integrator() {
  task::TaskDefinition d;
  d.name = "box-integrator";
  d.plant = std::make_unique<plant::LinearPlant>(Matrix::Zero(2, 2), Matrix::Identity(2, 2), 1.0,
                                                 plant::LinearPlant::Time::continuous);
  d.actions = task::ActionSpace::box(make_vector({-1, -0.5}), make_vector({1, 0.5}));
  d.initial = Box(make_vector({-12, -6}), make_vector({12, 6}));
  d.target = Region(Box(make_vector({-0.5, -0.25}), make_vector({0.5, 0.25})));
  d.deadline = 10;
  return task::Task(std::move(d));
}

// A 2-D integrator whose target has no centre: the union of a strip unbounded in x2 (a box with
// infinite bounds) and the half-plane x1 >= 9, so d(s) is the distance to the nearer member and
// the C code's membership test takes every form but the ball.
task::Task union_target_integrator() {
  task::TaskDefinition d;
  d.name = "union-integrator";
  d.plant = std::make_unique<plant::LinearPlant>(Matrix::Zero(2, 2), Matrix::Identity(2, 2), 1.0,
                                                 plant::LinearPlant::Time::continuous);
  d.actions = task::ActionSpace::box(make_vector({-1, -0.5}), make_vector({1, 0.5}));
  d.initial = Box(make_vector({-12, -6}), make_vector({12, 6}));
  const double inf = std::numeric_limits<double>::infinity();
  d.target = Region::union_of({Region(Box::with_infinite_bounds(make_vector({-0.5, -inf}), make_vector({0.5, inf}))),
                               Region(HalfSpace(make_vector({-1, 0}), -9.0))});
  d.deadline = 10;
  return task::Task(std::move(d));
}

constexpr const char* kEpisodeHarness = R"C(
#include <stdio.h>
#include "policy.h"
/* Reads episodes: "n" then n + 1 states x_0..x_n; prints the action policy_control gives at each
 * x_0..x_{n-1}, advancing the episode with the next state. */
int main(void) {
  int n;
  while (scanf("%d", &n) == 1) {
    policy_episode e;
    float x[policy_STATE_DIM], act[policy_ACT_DIM];
    int t, i;
    for (i = 0; i < policy_STATE_DIM; ++i) if (scanf("%f", &x[i]) != 1) return 1;
    policy_reset(&e, x);
    for (t = 0; t < n; ++t) {
      policy_control(&e, x, act);
      for (i = 0; i < policy_ACT_DIM; ++i) printf("%.9g ", act[i]);
      printf("\n");
      for (i = 0; i < policy_STATE_DIM; ++i) if (scanf("%f", &x[i]) != 1) return 1;
      policy_advance(&e, x);
    }
  }
  return 0;
}
)C";

struct EpisodeCase {
  task::Task (*task)();
  ObservationKind observation;
  reward::RewardKind reward;
};

class CEpisodeTest : public ::testing::TestWithParam<EpisodeCase> {};

// The episode functions rebuild dsrl's observation from the states alone: the actions they give
// along dsrl episodes are the policy's on dsrl's observations.
TEST_P(CEpisodeTest, KeepsTimeBalanceAndReachedAsDsrlDoes) {
  env::Env env = make_env(GetParam().task(), GetParam().observation, GetParam().reward);
  const nn::Mlp<float> actor = testing::random_actor(env.observation_dim(), env.action_dim(), {32}, 41);
  const ExportedPolicy policy = export_sac_policy(actor, env);
  const CExport code = to_c(policy, env.task(), "policy");
  ASSERT_TRUE(code.has_episode);
  TempDir dir;
  write_c(code, dir.path().string());
  testing::write_text(dir.file("main.c"), kEpisodeHarness);
  const std::string program = testing::compile(dir, {dir.file("main.c"), dir.file("policy.c")}, "episode");

  testing::ReferencePolicy reference(actor, env);
  Rng rng(17);
  std::string input;
  std::vector<Vector> expected;
  int reached = 0;
  for (int episode = 0; episode < 60; ++episode) {
    // The C code reads the states as float: its distances differ from dsrl's by float rounding.
    Vector x0(env.task().state_dim());
    for (Eigen::Index i = 0; i < x0.size(); ++i) {
      x0[i] = static_cast<float>(env.task().initial().low()[i] +
                                 rng.uniform() * (env.task().initial().high()[i] - env.task().initial().low()[i]));
    }
    env.reset(x0);
    std::vector<Vector> states{x0};
    while (!env.episode_done()) {
      expected.push_back(reference(env.observation()));
      // Towards the target, with noise.
      Vector u = (-0.4 * env.state()).cwiseMax(env.action_low()).cwiseMin(env.action_high());
      for (Eigen::Index i = 0; i < u.size(); ++i) u[i] += rng.uniform(-0.3, 0.3);
      env.step(u);
      states.push_back(env.state());
    }
    reached += env.reached() ? 1 : 0;
    input += fmt::format("{}\n", states.size() - 1);
    for (const Vector& s : states) {
      for (Eigen::Index i = 0; i < s.size(); ++i) input += fmt::format("{:.9g} ", s[i]);
      input += "\n";
    }
  }
  EXPECT_GT(reached, 10) << "too few episodes reached the target to test the balance";
  EXPECT_LT(reached, 60) << "every episode reached the target";
  testing::write_text(dir.file("episodes.txt"), input);
  ASSERT_EQ(testing::run("'" + program + "' < '" + dir.file("episodes.txt") + "'", dir.file("act.txt")), 0)
      << testing::read_text(dir.file("act.txt"));
  const std::vector<double> actions = testing::read_numbers(dir.file("act.txt"));
  ASSERT_EQ(actions.size(), expected.size() * env.action_dim());
  double worst = 0.0;
  for (std::size_t k = 0; k < expected.size(); ++k) {
    for (int i = 0; i < env.action_dim(); ++i) {
      worst = std::max(worst, std::abs(actions[k * env.action_dim() + i] - expected[k][i]));
    }
  }
  EXPECT_LT(worst, 1e-5);
}

INSTANTIATE_TEST_SUITE_P(
    Rewards, CEpisodeTest,
    ::testing::Values(EpisodeCase{integrator, ObservationKind::rmdp_compact, reward::RewardKind::ds},
                      EpisodeCase{integrator, ObservationKind::rmdp_compact, reward::RewardKind::ds_pac},
                      EpisodeCase{integrator, ObservationKind::rmdp, reward::RewardKind::ds},
                      EpisodeCase{integrator, ObservationKind::rmdp, reward::RewardKind::ds_pac},
                      EpisodeCase{integrator, ObservationKind::rmdp, reward::RewardKind::pbrs},
                      EpisodeCase{integrator, ObservationKind::time, reward::RewardKind::distance},
                      EpisodeCase{box_target_integrator, ObservationKind::rmdp_compact, reward::RewardKind::ds},
                      EpisodeCase{box_target_integrator, ObservationKind::rmdp_compact, reward::RewardKind::episodic},
                      EpisodeCase{union_target_integrator, ObservationKind::rmdp_compact, reward::RewardKind::ds},
                      EpisodeCase{union_target_integrator, ObservationKind::rmdp, reward::RewardKind::ds_pac}));

TEST(CExport, RmdpWithARewardItCannotReproduceSaysWhatTheLoopMustSupply) {
  const env::Env env = make_env(integrator(), ObservationKind::rmdp, reward::RewardKind::distance);
  const ExportedPolicy policy = export_sac_policy(testing::random_actor(env.observation_dim(), 1, {8}, 1), env);
  const CExport code = to_c(policy, env.task(), "policy");
  EXPECT_FALSE(code.has_episode);
  EXPECT_NE(code.header.find("No episode functions"), std::string::npos);
  EXPECT_THROW(to_c(policy, task::builtin_task("dcmotor"), "policy"), InvalidArgument);
}

// --- verifier files ---------------------------------------------------------------------------

TEST(VerifierFiles, SetsWithoutACentreKeepTheirForm) {
  const task::Task t = union_target_integrator();
  const nlohmann::json j = nlohmann::json::parse(polar_specification_json(t, 10));
  const nlohmann::json expected = {
      {"union", {{{"box", {"-0.5:0.5", "-inf:inf"}}}, {{"half_space", {{"a", {-1.0, 0.0}}, {"b", -9.0}}}}}}};
  EXPECT_EQ(j["target"], expected) << j["target"].dump();
  const std::string text = verification_problem_text(t, 10);
  EXPECT_NE(text.find("union of 2 sets: box [-0.5:0.5, -inf:inf] (unbounded where a bound is inf); or "
                      "half-space a.x <= -9 with a = [-1, 0]"),
            std::string::npos)
      << text;
}

}  // namespace
}  // namespace dsrl::controller
