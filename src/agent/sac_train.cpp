#include "dsrl/agent/sac_train.h"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <vector>

#include "dsrl/core/error.h"

namespace dsrl::agent {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

constexpr char kMagic[8] = {'D', 'S', 'R', 'L', 'C', 'K', 'P', 'T'};
constexpr const char* kCsvHeader =
    "step,wall_s,steps_per_s,episodes,ds_rate,eval_return,train_return,critic_loss,actor_loss,"
    "ent_coef,ent_coef_loss,updates";

std::uint64_t fnv1a(const std::string& bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  // Eight bytes per round keeps checksumming a large replay buffer cheap.
  std::size_t i = 0;
  for (; i + 8 <= bytes.size(); i += 8) {
    std::uint64_t w;
    std::memcpy(&w, bytes.data() + i, 8);
    h = (h ^ w) * 0x100000001b3ULL;
  }
  for (; i < bytes.size(); ++i) h = (h ^ static_cast<unsigned char>(bytes[i])) * 0x100000001b3ULL;
  return h;
}

class Writer {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  template <class T>
  void put_array(const T* p, std::size_t n) {
    put<std::uint64_t>(n);
    out_.append(reinterpret_cast<const char*>(p), n * sizeof(T));
  }
  void put_string(const std::string& s) { put_array(s.data(), s.size()); }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(const std::string& bytes, std::string path) : bytes_(bytes), path_(std::move(path)) {}
  template <class T>
  T get() {
    T v;
    take(&v, sizeof(T));
    return v;
  }
  template <class T>
  void get_array(T* p, std::size_t expected, const char* what) {
    const auto n = get<std::uint64_t>();
    if (n != expected)
      throw ParseError(fmt::format("{}: checkpoint field '{}' has {} values, this run expects {}",
                                   path_, what, n, expected));
    take(p, n * sizeof(T));
  }
  std::string get_string() {
    const auto n = get<std::uint64_t>();
    need(n);
    std::string s(bytes_.data() + pos_, n);
    pos_ += n;
    return s;
  }
  bool done() const { return pos_ == bytes_.size(); }

 private:
  void need(std::size_t n) const {
    if (n > bytes_.size() - pos_)
      throw ParseError(fmt::format("{}: checkpoint is truncated", path_));
  }
  void take(void* p, std::size_t n) {
    need(n);
    std::memcpy(p, bytes_.data() + pos_, n);
    pos_ += n;
  }
  const std::string& bytes_;
  std::string path_;
  std::size_t pos_ = 0;
};

void put_rng(Writer& w, const Rng& rng) {
  for (auto word : rng.state().words) w.put(word);
  w.put<std::uint8_t>(rng.state().has_spare_normal ? 1 : 0);
  w.put(rng.state().spare_normal);
}
void get_rng(Reader& r, Rng& rng) {
  Rng::State s;
  for (auto& word : s.words) word = r.get<std::uint64_t>();
  s.has_spare_normal = r.get<std::uint8_t>() != 0;
  s.spare_normal = r.get<double>();
  rng.set_state(s);
}
void put_params(Writer& w, std::span<const float> p) { w.put_array(p.data(), p.size()); }
void get_params(Reader& r, std::span<float> p, const char* what) {
  r.get_array(p.data(), p.size(), what);
}
void put_adam(Writer& w, const nn::Adam<float>& a) {
  w.put<std::int64_t>(a.steps());
  put_params(w, a.first_moment());
  put_params(w, a.second_moment());
}
void get_adam(Reader& r, nn::Adam<float>& a, const char* what) {
  a.set_steps(r.get<std::int64_t>());
  get_params(r, a.first_moment(), what);
  get_params(r, a.second_moment(), what);
}

/// Reads a whole checkpoint file, checks magic, version and checksum, returns the payload.
std::string read_payload(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot open checkpoint", path));
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string file = ss.str();
  const std::size_t header = sizeof(kMagic) + sizeof(std::uint32_t) + sizeof(std::uint64_t);
  if (file.size() < header + sizeof(std::uint64_t) || std::memcmp(file.data(), kMagic, 8) != 0)
    throw ParseError(fmt::format("{}: not a dsrl checkpoint (bad magic)", path));
  std::uint32_t version;
  std::uint64_t size;
  std::memcpy(&version, file.data() + 8, 4);
  std::memcpy(&size, file.data() + 12, 8);
  if (version != kSacCheckpointVersion)
    throw ParseError(fmt::format("{}: checkpoint format version {}, this build reads version {}",
                                 path, version, kSacCheckpointVersion));
  if (size != file.size() - header - sizeof(std::uint64_t))
    throw ParseError(fmt::format("{}: checkpoint is truncated or has trailing bytes", path));
  std::string payload = file.substr(header, size);
  std::uint64_t checksum;
  std::memcpy(&checksum, file.data() + header + size, 8);
  if (checksum != fnv1a(payload))
    throw ParseError(fmt::format("{}: checkpoint is corrupt (checksum mismatch)", path));
  return payload;
}

void write_file_atomically(const std::string& path, const std::string& payload) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(fmt::format("{}: cannot write checkpoint", tmp));
    out.write(kMagic, 8);
    const std::uint32_t version = kSacCheckpointVersion;
    const std::uint64_t size = payload.size();
    const std::uint64_t checksum = fnv1a(payload);
    out.write(reinterpret_cast<const char*>(&version), 4);
    out.write(reinterpret_cast<const char*>(&size), 8);
    out.write(payload.data(), static_cast<std::streamsize>(payload.size()));
    out.write(reinterpret_cast<const char*>(&checksum), 8);
    if (!out) throw Error(fmt::format("{}: writing the checkpoint failed", tmp));
  }
  std::filesystem::rename(tmp, path);
}

std::string fmt_value(double v) {
  if (std::isnan(v)) return "nan";
  return fmt::format("{:.9g}", v);
}

// Running means since the last progress row.
struct Window {
  double critic = 0, actor = 0, ent = 0, ent_loss = 0;
  std::int64_t updates = 0;
  double returns = 0;
  std::int64_t episodes = 0;
  double mean(double sum, std::int64_t n) const {
    return n > 0 ? sum / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
  }
};

// Everything of a run that a checkpoint holds besides the agent and the buffer.
struct LoopState {
  std::int64_t t = 0, episodes = 0;
  double wall_s = 0, eval_s = 0, checkpoint_s = 0;
  Rng env_rng, act_rng, update_rng;
  Vector episode_s0;
  std::vector<double> episode_actions;  // env actions of the current episode, for replay
  double episode_return = 0;
};

nlohmann::json meta_of(const SacAgent& agent, const nlohmann::json& identity, std::int64_t step) {
  return {{"format", "dsrl-sac"},       {"obs_dim", agent.obs_dim()},
          {"act_dim", agent.act_dim()}, {"hidden", agent.config().hidden},
          {"identity", identity},       {"step", step}};
}

void save_checkpoint(const std::string& path, SacAgent& agent, const ReplayBuffer& buffer,
                     const LoopState& s, const nlohmann::json& identity) {
  Writer w;
  w.put_string(meta_of(agent, identity, s.t).dump());
  w.put(s.t);
  w.put(s.episodes);
  w.put(s.wall_s);
  w.put(s.eval_s);
  w.put(s.checkpoint_s);
  put_rng(w, s.env_rng);
  put_rng(w, s.act_rng);
  put_rng(w, s.update_rng);
  put_params(w, agent.actor().params());
  for (int k = 0; k < 2; ++k) put_params(w, agent.critic(k).params());
  for (int k = 0; k < 2; ++k) put_params(w, agent.critic_target(k).params());
  put_adam(w, agent.actor_optimizer());
  for (int k = 0; k < 2; ++k) put_adam(w, agent.critic_optimizer(k));
  put_adam(w, agent.ent_coef_optimizer());
  w.put(agent.log_ent_coef());
  w.put<std::int64_t>(agent.num_updates());
  const std::int64_t n = buffer.size();
  w.put(n);
  w.put(buffer.position());
  w.put_array(buffer.obs().data(), static_cast<std::size_t>(n * buffer.obs_dim()));
  w.put_array(buffer.actions().data(), static_cast<std::size_t>(n * buffer.act_dim()));
  w.put_array(buffer.rewards().data(), static_cast<std::size_t>(n));
  w.put_array(buffer.next_obs().data(), static_cast<std::size_t>(n * buffer.obs_dim()));
  w.put_array(buffer.terminated().data(), static_cast<std::size_t>(n));
  w.put_array(s.episode_s0.data(), static_cast<std::size_t>(s.episode_s0.size()));
  w.put_array(s.episode_actions.data(), s.episode_actions.size());
  w.put(s.episode_return);
  write_file_atomically(path, w.bytes());
}

void refuse_foreign(const std::string& path, const nlohmann::json& stored,
                    const nlohmann::json& expected) {
  if (stored.value("format", "") != "dsrl-sac")
    throw Error(fmt::format("{}: not a SAC checkpoint", path));
  std::vector<std::string> diffs;
  for (const char* key : {"obs_dim", "act_dim", "hidden"})
    if (stored.value(key, nlohmann::json()) != expected[key])
      diffs.push_back(fmt::format("{} {} vs {}", key, stored.value(key, nlohmann::json()).dump(),
                                  expected[key].dump()));
  const auto& si = stored.value("identity", nlohmann::json::object());
  for (const auto& [key, value] : expected["identity"].items())
    if (!si.contains(key) || si[key] != value)
      diffs.push_back(fmt::format("{} {} vs {}", key, si.contains(key) ? si[key].dump() : "missing",
                                  value.dump()));
  if (!diffs.empty())
    throw Error(fmt::format("{}: checkpoint belongs to another run (stored vs this run: {})", path,
                            fmt::join(diffs, "; ")));
}

void load_checkpoint(const std::string& path, SacAgent& agent, ReplayBuffer& buffer, LoopState& s,
                     const nlohmann::json& identity) {
  const std::string payload = read_payload(path);
  Reader r(payload, path);
  nlohmann::json stored;
  try {
    stored = nlohmann::json::parse(r.get_string());
  } catch (const nlohmann::json::exception&) {
    throw ParseError(fmt::format("{}: checkpoint header is not valid JSON", path));
  }
  refuse_foreign(path, stored, meta_of(agent, identity, 0));
  s.t = r.get<std::int64_t>();
  s.episodes = r.get<std::int64_t>();
  s.wall_s = r.get<double>();
  s.eval_s = r.get<double>();
  s.checkpoint_s = r.get<double>();
  get_rng(r, s.env_rng);
  get_rng(r, s.act_rng);
  get_rng(r, s.update_rng);
  get_params(r, agent.actor().params(), "actor");
  for (int k = 0; k < 2; ++k) get_params(r, agent.critic(k).params(), "critic");
  for (int k = 0; k < 2; ++k) get_params(r, agent.critic_target(k).params(), "critic target");
  get_adam(r, agent.actor_optimizer(), "actor optimiser");
  for (int k = 0; k < 2; ++k) get_adam(r, agent.critic_optimizer(k), "critic optimiser");
  get_adam(r, agent.ent_coef_optimizer(), "entropy optimiser");
  agent.log_ent_coef() = r.get<float>();
  agent.set_num_updates(r.get<std::int64_t>());
  const auto n = r.get<std::int64_t>();
  const auto pos = r.get<std::int64_t>();
  if (n > buffer.capacity())
    throw Error(fmt::format("{}: checkpoint holds {} transitions, more than this run's buffer ({})",
                            path, n, buffer.capacity()));
  const auto un = static_cast<std::size_t>(n);
  r.get_array(buffer.mutable_obs().data(), un * buffer.obs_dim(), "buffer observations");
  r.get_array(buffer.mutable_actions().data(), un * buffer.act_dim(), "buffer actions");
  r.get_array(buffer.mutable_rewards().data(), un, "buffer rewards");
  r.get_array(buffer.mutable_next_obs().data(), un * buffer.obs_dim(), "buffer next observations");
  r.get_array(buffer.mutable_terminated().data(), un, "buffer terminations");
  buffer.set_size_position(n, n == buffer.capacity() ? pos % buffer.capacity() : n);
  r.get_array(s.episode_s0.data(), static_cast<std::size_t>(s.episode_s0.size()), "episode start");
  const auto na = r.get<std::uint64_t>();
  if (na % static_cast<std::uint64_t>(agent.act_dim()) != 0 || na > (1u << 28))
    throw ParseError(fmt::format("{}: checkpoint episode record is malformed", path));
  s.episode_actions.resize(na);
  for (auto& a : s.episode_actions) a = r.get<double>();
  s.episode_return = r.get<double>();
  if (!r.done()) throw ParseError(fmt::format("{}: checkpoint has unexpected trailing data", path));
}

// Keeps the header and the rows up to `step` (rows after the checkpoint, written before an
// interruption, are dropped so that the resumed run writes them again).
void truncate_progress(const std::string& path, std::int64_t step) {
  std::ifstream in(path);
  if (!in) throw Error(fmt::format("{}: progress file to resume is missing", path));
  std::string line, kept;
  bool first = true;
  while (std::getline(in, line)) {
    if (first) {
      if (line != kCsvHeader) throw Error(fmt::format("{}: not a SAC progress file", path));
      kept += line + "\n";
      first = false;
      continue;
    }
    const long long row_step = std::atoll(line.c_str());
    if (row_step <= step) kept += line + "\n";
  }
  in.close();
  std::ofstream out(path, std::ios::trunc);
  out << kept;
}

}  // namespace

void TrainOptions::validate() const {
  require(steps >= 1, "train: steps must be >= 1, got {}", steps);
  require(eval_every >= 1, "train: eval-every must be >= 1, got {}", eval_every);
  require(checkpoint_every >= 0, "train: checkpoint-every must be >= 0, got {}", checkpoint_every);
  require(eval_points >= 1, "train: eval-points must be >= 1, got {}", eval_points);
  require(!resume || !out_dir.empty(), "train: --resume needs an output directory");
}

TrainResult train_sac(const env::Env& env_in, const SacConfig& config,
                      const TrainOptions& options) {
  options.validate();
  config.validate();
  require(!env_in.discrete_actions(),
          "train: SAC needs continuous actions; task '{}' has {} discrete actions",
          env_in.task().name(), env_in.num_actions());
  const auto t_start = Clock::now();
  env::Env env = env_in, eval_env = env_in;
  const int obs_dim = env.observation_dim(), act_dim = env.action_dim();
  const int state_dim = env.task().state_dim();

  // What the run trains on, as dsrl eval rebuilds it; the caller's fields come on top.
  const reward::RewardParameters& p = env.config().reward_parameters;
  nlohmann::json identity = {
      {"task", env.task().name()},
      {"reward", reward::to_string(env.config().reward)},
      {"obs", env::to_string(env.config().observation)},
      {"deadline", env.deadline()},
      {"reward_parameters", {p.reach_reward, p.fail_reward, p.unsafe_weight, p.unsafe_margin}}};
  identity.update(options.identity);
  identity["seed"] = options.seed;
  identity["eval_every"] = options.eval_every;
  identity["eval_points"] = options.eval_points;
  identity["eval_seed"] = options.eval_seed;
  identity["batch"] = config.batch_size;
  identity["buffer_size"] = config.buffer_size;
  identity["learning_starts"] = config.learning_starts;
  identity["learning_rate"] = config.learning_rate;
  identity["gamma"] = config.gamma;
  identity["tau"] = config.tau;
  identity["train_freq"] = config.train_freq;
  identity["gradient_steps"] = config.gradient_steps;
  identity["ent_coef"] = config.initial_ent_coef;
  identity["learn_ent_coef"] = config.learn_ent_coef;
  identity["target_entropy"] = config.target_entropy.value_or(-double(act_dim));

  Rng root(options.seed);
  Rng init_rng = root.split();
  LoopState s;
  s.env_rng = root.split();
  s.act_rng = root.split();
  s.update_rng = root.split();
  s.episode_s0 = Vector::Zero(state_dim);
  s.episode_actions.reserve(static_cast<std::size_t>(env.deadline()) * act_dim);
  SacAgent agent(obs_dim, act_dim, config, init_rng);
  ReplayBuffer buffer(obs_dim, act_dim, std::min(config.buffer_size, options.steps));

  std::vector<Vector> eval_starts(options.eval_points, Vector::Zero(state_dim));
  {
    Rng eval_rng(options.eval_seed);
    for (auto& s0 : eval_starts) env.task().initial().sample(eval_rng, s0);
  }

  const bool write_files = !options.out_dir.empty();
  const std::string ckpt_path = options.out_dir + "/policy.dsrl";
  const std::string csv_path = options.out_dir + "/progress.csv";
  if (write_files) std::filesystem::create_directories(options.out_dir);
  Vector env_action = Vector::Zero(act_dim);
  const Vector low = env.action_low(), span = env.action_high() - env.action_low();

  if (options.resume) {
    load_checkpoint(ckpt_path, agent, buffer, s, identity);
    truncate_progress(csv_path, s.t);
    // Rebuild the episode in flight by replaying its actions (the plant is deterministic).
    env.reset(s.episode_s0);
    for (std::size_t i = 0; i < s.episode_actions.size(); i += act_dim) {
      for (int k = 0; k < act_dim; ++k) env_action(k) = s.episode_actions[i + k];
      env.step(env_action);
    }
  } else {
    env.reset(s.env_rng);
    s.episode_s0 = env.state();
    if (write_files) {
      std::ofstream csv(csv_path, std::ios::trunc);
      if (!csv) throw Error(fmt::format("{}: cannot write", csv_path));
      csv << kCsvHeader << '\n';
    }
  }
  std::FILE* csv = nullptr;
  if (write_files) {
    csv = std::fopen(csv_path.c_str(), "a");
    if (csv == nullptr) throw Error(fmt::format("{}: cannot append", csv_path));
  }
  const bool show = options.progress_line == 1 || (options.progress_line == -1 && isatty(2) != 0);

  Eigen::VectorXf obs(obs_dim), next_obs(obs_dim), action(act_dim);
  Window win;
  TrainResult result;
  const double wall_before = s.wall_s;
  auto wall_now = [&] { return wall_before + seconds_since(t_start); };
  double last_row_wall = s.wall_s;
  std::int64_t last_row_step = s.t;
  std::int64_t last_checkpoint_step = s.t;
  std::int64_t checkpoints_written = 0;
  double last_ds = std::numeric_limits<double>::quiet_NaN(), last_return = last_ds;
  auto last_line = Clock::now();

  auto evaluate = [&] {
    int safe = 0;
    double total = 0;
    Rng unused(0);
    for (const auto& s0 : eval_starts) {
      eval_env.reset(s0);
      while (!eval_env.episode_done()) {
        eval_env.observation(obs);
        agent.act(obs, true, unused, action);
        env_action = low + (0.5 * (action.cast<double>().array() + 1.0) * span.array()).matrix();
        eval_env.step(env_action);
      }
      safe += eval_env.summary().deadline_safe ? 1 : 0;
      total += eval_env.summary().episode_return;
    }
    last_ds = static_cast<double>(safe) / options.eval_points;
    last_return = total / options.eval_points;
  };

  while (s.t < options.steps) {
    env.observation(obs);
    if (s.t < config.learning_starts) {
      for (int k = 0; k < act_dim; ++k)
        action(k) = static_cast<float>(s.act_rng.uniform(-1.0, 1.0));
    } else {
      agent.act(obs, false, s.act_rng, action);
    }
    env_action = low + (0.5 * (action.cast<double>().array() + 1.0) * span.array()).matrix();
    const env::StepResult step = env.step(env_action);
    for (int k = 0; k < act_dim; ++k) s.episode_actions.push_back(env_action(k));
    env.observation(next_obs);
    buffer.add(obs, action, static_cast<float>(step.reward), next_obs, step.terminated);
    s.episode_return += step.reward;
    ++s.t;
    if (step.done()) {
      ++s.episodes;
      win.returns += s.episode_return;
      ++win.episodes;
      s.episode_return = 0;
      s.episode_actions.clear();
      env.reset(s.env_rng);
      s.episode_s0 = env.state();
    }
    if (s.t > config.learning_starts && s.t % config.train_freq == 0) {
      for (int g = 0; g < config.gradient_steps; ++g) {
        const SacLosses l = agent.update(buffer, s.update_rng);
        win.critic += l.critic_loss;
        win.actor += l.actor_loss;
        win.ent += l.ent_coef;
        win.ent_loss += l.ent_coef_loss;
        ++win.updates;
      }
    }
    if (s.t % options.eval_every == 0 || s.t == options.steps) {
      const auto t_eval = Clock::now();
      evaluate();
      s.eval_s += seconds_since(t_eval);
      const double now = wall_now();
      const double rate = (s.t - last_row_step) / std::max(now - last_row_wall, 1e-9);
      if (csv != nullptr) {
        const std::string row = fmt::format(
            "{},{:.3f},{:.1f},{},{},{},{},{},{},{},{},{}\n", s.t, now, rate, s.episodes,
            fmt_value(last_ds), fmt_value(last_return),
            fmt_value(win.mean(win.returns, win.episodes)),
            fmt_value(win.mean(win.critic, win.updates)),
            fmt_value(win.mean(win.actor, win.updates)), fmt_value(win.mean(win.ent, win.updates)),
            fmt_value(win.mean(win.ent_loss, win.updates)), agent.num_updates());
        std::fputs(row.c_str(), csv);
        std::fflush(csv);
      }
      win = Window{};
      last_row_wall = now;
      last_row_step = s.t;
      const bool checkpoint_due = options.checkpoint_every == 0 || s.t == options.steps ||
                                  s.t - last_checkpoint_step >= options.checkpoint_every;
      if (write_files && options.checkpoints && checkpoint_due) {
        last_checkpoint_step = s.t;
        ++checkpoints_written;
        const auto t_ckpt = Clock::now();
        s.wall_s = wall_now();
        save_checkpoint(ckpt_path, agent, buffer, s, identity);
        s.checkpoint_s += seconds_since(t_ckpt);
      }
    }
    if (show &&
        (Clock::now() - last_line > std::chrono::milliseconds(250) || s.t == options.steps)) {
      last_line = Clock::now();
      const double now = wall_now();
      const double rate = s.t / std::max(now, 1e-9);
      std::fprintf(stderr, "\rtrain: step %lld/%lld  %.0f steps/s  ETA %.0fs  ds_rate %s   ",
                   static_cast<long long>(s.t), static_cast<long long>(options.steps), rate,
                   (options.steps - s.t) / std::max(rate, 1e-9), fmt_value(last_ds).c_str());
      if (s.t == options.steps) std::fputc('\n', stderr);
    }
  }
  if (csv != nullptr) std::fclose(csv);
  s.wall_s = wall_now();
  result.steps = s.t;
  result.episodes = s.episodes;
  result.updates = agent.num_updates();
  result.wall_s = s.wall_s;
  result.eval_s = s.eval_s;
  result.checkpoint_s = s.checkpoint_s;
  result.checkpoints = checkpoints_written;
  result.steps_per_s = s.t / std::max(s.wall_s, 1e-9);
  result.train_steps_per_s = s.t / std::max(s.wall_s - s.eval_s - s.checkpoint_s, 1e-9);
  result.final_ds_rate = last_ds;
  result.final_eval_return = last_return;
  return result;
}

Eigen::VectorXf SacPolicy::act(const Eigen::Ref<const Eigen::VectorXf>& obs) const {
  require(obs.size() == actor.input_size(),
          "SacPolicy::act: expected {} observations, got {}", actor.input_size(),
          obs.size());
  nn::MlpBatch<float> batch(actor, 1);
  batch.input().col(0) = obs;
  nn::forward(actor, batch);
  Eigen::MatrixXf a(actor.output_size() / 2, 1);
  nn::SquashedGaussian<float>::mean_action(batch.output(), a);
  return a.col(0);
}

SacPolicy load_sac_policy(const std::string& path) {
  const std::string payload = read_payload(path);
  Reader r(payload, path);
  nlohmann::json meta;
  try {
    meta = nlohmann::json::parse(r.get_string());
  } catch (const nlohmann::json::exception&) {
    throw ParseError(fmt::format("{}: checkpoint header is not valid JSON", path));
  }
  if (meta.value("format", "") != "dsrl-sac")
    throw ParseError(fmt::format("{}: not a SAC checkpoint", path));
  const int obs_dim = meta.at("obs_dim"), act_dim = meta.at("act_dim");
  SacPolicy policy{meta,
                   nn::Mlp<float>(obs_dim, meta.at("hidden").get<std::vector<int>>(), 2 * act_dim)};
  r.get<std::int64_t>();
  r.get<std::int64_t>();
  for (int i = 0; i < 3; ++i) r.get<double>();
  Rng scratch;
  for (int i = 0; i < 3; ++i) get_rng(r, scratch);
  get_params(r, policy.actor.params(), "actor");
  return policy;
}

}  // namespace dsrl::agent
