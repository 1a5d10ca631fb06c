"""Training runs, evaluation and the P* bracket."""

import os
from collections.abc import Mapping

from . import _dsrl

try:
    import tomllib as _toml
except ImportError:  # Python < 3.11
    try:
        import tomli as _toml
    except ImportError:
        _toml = None


def _fields(options):
    """(name, value) pairs, the C++ side writes each value as TOML; names as `dsrl train` spells
    them (buffer_size = buffer-size); None leaves a field at its default."""
    out = []
    for key, value in options.items():
        if not isinstance(key, str):
            raise _dsrl.InvalidArgument(f"train: option names must be strings (got {key!r})")
        if value is None:
            continue
        name = key.replace("_", "-")
        out.append((name, value))
    return out


def _split_config(config, overrides):
    """(config.toml path or None, fields, preset name or '')."""
    path, options = None, {}
    if isinstance(config, (str, os.PathLike)):
        path = config
    elif isinstance(config, Mapping):
        options = dict(config)
    elif config is not None:
        raise _dsrl.InvalidArgument(
            "train: config must be a dict of `dsrl train` options or a path to a config.toml")
    options.update(overrides)
    preset = options.pop("preset", None) or ""
    if not isinstance(preset, str):
        raise _dsrl.InvalidArgument("train: preset must be a name (a str)")
    return path, _fields(options), preset


def train(config, out, *, resume=False, overwrite=False, progress=None, **options):
    """Trains a run in directory `out` (run::train) and returns it as a dsrl.Run.

    config: a dict whose keys are `dsrl train`'s option names ('task', 'steps', 'hidden',
    'buffer-size' or buffer_size, ..., 'preset'), or the path of a config.toml (a run's own, or
    one you wrote); keyword options override it. progress: True/False for the progress line on stderr
    (None: when stderr is a terminal). Ctrl-C stops training at a step and raises
    KeyboardInterrupt; the last checkpoint is on disk and resume=True continues from it. A
    directory that holds a run is refused unless resume=True (continue it) or overwrite=True
    (replace it); one that another process trains in is refused, naming its pid.
    """
    path, fields, preset = _split_config(config, options)
    summary = _dsrl.train(path, fields, preset, os.fspath(out), bool(resume),
                          bool(overwrite), progress)
    return Run(out, summary)


def resolved_config(config, **options):
    """The configuration train() would use, as a dict (every field, before task defaults)."""
    path, fields, preset = _split_config(config, options)
    return _parse_toml(_dsrl.config_toml(path, fields, preset))


def _parse_toml(text):
    if _toml is None:
        raise _dsrl.Error("reading TOML needs Python 3.11's tomllib (or the tomli package)")
    return _toml.loads(text)


class Run:
    """A run directory: its configuration, progress log, policy and evaluations."""

    def __init__(self, path, summary=None):
        self.path = os.fspath(path)
        #: What train() returned (steps, wall_s, final_ds_rate, peak_ds_rate, metrics, ...);
        #: None for a run opened from disk.
        self.summary = summary

    @property
    def config(self):
        """config.toml as a dict (keys as `dsrl train` spells them)."""
        return _parse_toml(_dsrl.run_config_toml(self.path))

    def progress(self):
        """progress.csv as a dict of numpy columns, in file order (docs for the columns:
        run/progress.h)."""
        columns, data = _dsrl.read_progress(self.path)
        return {name: data[name] for name in columns}

    def policy(self, task=None, deadline=None):
        """The run's deterministic policy (dsrl.load_policy)."""
        return _dsrl.load_policy(self.path, task, deadline)

    def evaluate(self, points=1000, seed=0, *, write=True, confidence=0.95, interval="wilson"):
        """`dsrl eval --run`: the rate on `points` states drawn with `seed`; writes eval.json
        unless write=False. Returns its record as a dict."""
        return _dsrl.evaluate_run(self.path, points, seed, write, confidence, interval)

    def __repr__(self):
        return f"dsrl.Run({self.path!r})"


def evaluate(policy, task=None, points=1000, seed=0, *, obs=None, reward=None, deadline=None,
             threads=1, confidence=0.95, interval="wilson", episodes=False, shield=False,
             shield_budget=None, shield_search=True, margin=0.0, disturbance=None, **reward_params):
    """The deadline-safe rate of a deterministic policy on `points` initial states drawn
    uniformly from the task's initial box with `seed` (eval::evaluate; the same states as
    `dsrl eval --seed`).

    policy: a dsrl.Policy (load_policy, load_onnx), or any callable that takes a
    (batch, obs_dim) float64 array of observations and returns (batch, action_dim) actions
    ((batch,) for one input, or integer indices for a discrete task). A callable is called from
    one thread with the GIL held; threads > 1 is for dsrl.Policy only. obs, reward, deadline and
    reward parameters default to the policy's own (a run's, or an ONNX network's as `dsrl eval
    --controller` reads it) or to `dsrl train`'s (rmdp-compact, ds) and the task's deadline.

    Returns a dict: ds_rate, ci95 [lo, hi], the outcome rates (reach_rate, collision_rate,
    failure_rate, miss_rate) and counts (deadline_safe, reached, collided, failed, missed),
    mean_reach_step, mean_return, mean_return_to_reach, and the settings; with episodes=True
    also one dict per episode.

    shield=True also evaluates the policy behind the deadline-safe shield (`dsrl eval --shield`,
    docs/SHIELD.md) on the same states: the dict's "shield" holds the shielded rate, the share of
    states with a first plan, the intervention rate and the shield's time per step. shield_budget
    ("N" iterations or a time such as "5ms"), shield_search and margin are --shield-budget,
    --shield-search on/off and --margin. disturbance ("W" or "W,P", --disturbance) evaluates on a
    disturbed plant as well: "disturbed" holds the policy's rate alone there, and the shielded
    rate is then measured on it too.
    """
    for what, value in (("obs", obs), ("reward", reward), ("interval", interval)):
        if value is not None and not isinstance(value, str):
            raise _dsrl.InvalidArgument(f"evaluate: {what} must be a name (a str)")
    if shield_budget is not None and not isinstance(shield_budget, str):
        shield_budget = str(shield_budget)
    shield_options = {"shield": bool(shield), "budget": shield_budget, "search": bool(shield_search),
                      "margin": float(margin), "disturbance": disturbance}
    return _dsrl.evaluate(policy, task, points, seed, obs, reward, deadline, threads, confidence,
                          interval, bool(episodes), reward_params, shield_options)


def optimal(task, deadline=None, points=1000, seed=0, *, threads=1, max_iterations=None,
            max_starts=None, max_seconds=None, per_point=False):
    """The bracket [p_star_lo, p_star_hi] on P*, the best deadline-safe rate any controller can
    reach on `points` states drawn with `seed` (`dsrl optimal`; eval::optimal_bracket). The
    search budget defaults to `dsrl optimal`'s (eval::SearchBudget). With per_point=True also
    each state's status and witness actions."""
    return _dsrl.optimal(task, deadline, points, seed, threads, max_iterations, max_starts,
                         max_seconds, bool(per_point))
