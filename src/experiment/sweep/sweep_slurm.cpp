#include "dsrl/experiment/sweep/sweep_slurm.h"

#include <fmt/format.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>

#include "dsrl/core/archive.h"
#include "dsrl/core/error.h"

namespace dsrl::experiment {

namespace fs = std::filesystem;

namespace {

constexpr int kSlurmDefaultMaxArraySize = 1001;

// A value that goes into an #SBATCH line or the shell as it is.
void check_value(const std::string& value, const char* option, const char* allowed_extra) {
  for (char c : value) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) != 0 ||
                    std::string_view(allowed_extra).find(c) != std::string_view::npos;
    require(ok, "sweep slurm: {} '{}' holds '{}', which a #SBATCH line cannot take", option, value,
            c == '\n' ? std::string("a line break") : std::string(1, c));
  }
}

std::string shell_quoted(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

}  // namespace

std::optional<int> query_max_array_size() {
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(::popen("scontrol show config 2>/dev/null", "r"),
                                             ::pclose);
  if (!pipe) return std::nullopt;
  std::string text;
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe.get())) > 0;)
    text.append(buffer, n);
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    if (!line.starts_with("MaxArraySize")) continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    try {
      const int value = std::stoi(line.substr(eq + 1));
      if (value >= 1) return value;
    } catch (const std::exception&) {
    }
  }
  return std::nullopt;
}

SlurmScript write_slurm_script(const Sweep& sweep, const SlurmOptions& o) {
  require(o.cpus_per_task >= 1, "sweep slurm: --cpus-per-task must be >= 1 (got {})",
          o.cpus_per_task);
  require(o.entries_per_task >= 1, "sweep slurm: --entries-per-task must be >= 1 (got {})",
          o.entries_per_task);
  require(!o.max_parallel || *o.max_parallel >= 1, "sweep slurm: --max-parallel must be >= 1");
  require(!o.max_array_size || *o.max_array_size >= 1,
          "sweep slurm: --max-array-size must be >= 1");
  check_value(o.partition, "--partition", "-_.,");
  check_value(o.time, "--time", ":-");
  check_value(o.account, "--account", "-_.");
  check_value(o.qos, "--qos", "-_.");
  check_value(o.mem, "--mem", "");
  check_value(o.job_name, "--job-name", "-_.");
  for (const std::string& extra : o.extra) {
    require(!extra.empty() && extra.find('\n') == std::string::npos &&
                extra.find('\r') == std::string::npos,
            "sweep slurm: --sbatch '{}' must be one option on one line", extra);
  }
  const std::string dir = fs::absolute(sweep.dir()).lexically_normal().string();
  check_value(dir, "the sweep's directory", "/-_.+@%=,:");
  const std::string binary = o.dsrl_binary.empty() ? fs::read_symlink("/proc/self/exe").string()
                                                   : fs::absolute(o.dsrl_binary).string();

  SlurmScript out;
  if (o.max_array_size) {
    out.max_array_size = *o.max_array_size;
    out.max_array_size_from = "option";
  } else if (const auto queried = query_max_array_size()) {
    out.max_array_size = *queried;
    out.max_array_size_from = "scontrol";
  } else {
    out.max_array_size = kSlurmDefaultMaxArraySize;
    out.max_array_size_from = "default";
  }
  const std::size_t per = static_cast<std::size_t>(o.entries_per_task);
  out.tasks = (sweep.size() + per - 1) / per;
  out.stride = per > 1 ? out.tasks : 0;
  // Task ids run 0..MaxArraySize-1, so a chunk holds MaxArraySize tasks.
  const std::size_t chunk = static_cast<std::size_t>(out.max_array_size);
  out.chunks = (out.tasks + chunk - 1) / chunk;
  const std::string throttle = o.max_parallel ? fmt::format("%{}", *o.max_parallel) : "";

  std::string s = "#!/bin/bash\n";
  s += fmt::format(
      "# The sweep {} ({} entries) as a Slurm job array, written by dsrl sweep slurm.\n"
      "# Submit with: bash {}/slurm/submit.sh   (progress: dsrl sweep status {})\n",
      dir, sweep.size(), dir, dir);
  s += fmt::format("#SBATCH --job-name={}\n", o.job_name);
  s += "#SBATCH --ntasks=1\n";
  s += fmt::format("#SBATCH --cpus-per-task={}\n", o.cpus_per_task);
  if (!o.partition.empty()) s += fmt::format("#SBATCH --partition={}\n", o.partition);
  if (!o.time.empty()) s += fmt::format("#SBATCH --time={}\n", o.time);
  if (!o.account.empty()) s += fmt::format("#SBATCH --account={}\n", o.account);
  if (!o.qos.empty()) s += fmt::format("#SBATCH --qos={}\n", o.qos);
  if (!o.mem.empty()) s += fmt::format("#SBATCH --mem={}\n", o.mem);
  // A pre-empted or requeued task starts again and resumes its entry from its checkpoint.
  s += "#SBATCH --requeue\n";
  s += "#SBATCH --open-mode=append\n";
  s += fmt::format("#SBATCH --output={}/logs/slurm-%A_%a.out\n", dir);
  if (out.chunks == 1) s += fmt::format("#SBATCH --array=0-{}{}\n", out.tasks - 1, throttle);
  for (const std::string& extra : o.extra) s += fmt::format("#SBATCH {}\n", extra);
  s += "\n# One thread per run: the results do not depend on it, and the task asked for one CPU.\n";
  s += "export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1\n";
  s += fmt::format("exec {} sweep run {} --index-from-env{}\n", shell_quoted(binary),
                   shell_quoted(dir), out.stride > 0 ? fmt::format(" --stride {}", out.stride) : "");

  std::string submit = "#!/bin/bash\n";
  submit += fmt::format(
      "# Submits {} ({} tasks in {} chunk(s) of at most MaxArraySize = {}, from {}); prints the "
      "job ids.\n",
      dir + "/slurm/sweep.sbatch", out.tasks, out.chunks, out.max_array_size,
      out.max_array_size_from);
  submit += "set -euo pipefail\nprevious=\"\"\n";
  for (std::size_t c = 0; c < out.chunks; ++c) {
    const std::size_t first = c * chunk;
    const std::size_t count = std::min(chunk, out.tasks - first);
    // A throttled sweep runs its chunks one after another, so the throttle holds for all of it.
    const std::string after = o.max_parallel ? "${previous:+--dependency=afterany:$previous} " : "";
    submit += fmt::format(
        "previous=$(sbatch --parsable {}--array=0-{}{} --export=ALL,DSRL_SWEEP_OFFSET={} {})\n"
        "previous=${{previous%%;*}}\necho \"$previous\"\n",
        after, count - 1, throttle, first, shell_quoted(dir + "/slurm/sweep.sbatch"));
  }

  const fs::path slurm = fs::path(dir) / "slurm";
  std::error_code ec;
  fs::create_directories(slurm, ec);
  fs::create_directories(fs::path(dir) / "logs", ec);
  out.script = (slurm / "sweep.sbatch").string();
  out.submit = (slurm / "submit.sh").string();
  write_file_atomically(out.script, s);
  write_file_atomically(out.submit, submit);
  ::chmod(out.script.c_str(), 0755);
  ::chmod(out.submit.c_str(), 0755);
  return out;
}

}  // namespace dsrl::experiment
