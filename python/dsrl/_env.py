"""dsrl.Env: one environment with Gymnasium's API (a gymnasium.Env when Gymnasium is installed)."""

from . import _dsrl, spaces

try:
    import gymnasium as _gymnasium
    _Base = _gymnasium.Env
except ImportError:
    _gymnasium = None
    _Base = object


class Env(_Base):
    """A reach-avoid task with a reward, an observation and a deadline (env::Env).

    reset(seed=S) draws s_0 from the task's initial box with dsrl's generator seeded with S;
    sample_action() draws a uniform action from the same generator and reset() without a seed
    continues it, so that the episodes of a random policy are those of `dsrl rollout --seed S`.

    step(action) returns (obs, reward, terminated, truncated, info); info holds t, state,
    reached, collided, failed, deadline_safe (False until the episode ends), balance, and at the
    end of an episode outcome ('deadline-safe', 'collision', 'failure', 'miss'), is_success and
    episode_return. Stepping after the end of an episode raises dsrl.InvalidArgument.

    observation_scale: the box the state entries are scaled by, a (low, high) pair or a
    dsrl.Policy of a run (its input map); None takes the task's observation box. Give a run's
    policy here to observe another task as that policy was trained to.
    """

    metadata = {"render_modes": []}
    render_mode = None

    def __init__(self, task, reward="ds", obs="rmdp-compact", deadline=None, *,
                 observation_scale=None, **reward_params):
        _check_name("reward", reward)
        _check_name("obs", obs)
        self._core = _dsrl.EnvCore(task, reward, obs, deadline, reward_params,
                                   _scale_of(observation_scale))
        self.observation_space = spaces.observation_space(self._core.observation_dim)
        self.action_space = spaces.action_space(self._core)

    def reset(self, *, seed=None, options=None):
        """Starts an episode: s_0 drawn with the generator (reseeded if seed is given), or
        options={'state': s0} to start from s0 (the generator is not used)."""
        state = None
        if options:
            unknown = set(options) - {"state"}
            if unknown:
                raise _dsrl.InvalidArgument(
                    f"reset: unknown option(s) {sorted(unknown)} (options: 'state')")
            state = options.get("state")
        if _gymnasium is not None:
            super().reset(seed=seed)
        return self._core.reset(seed, state)

    def step(self, action):
        return self._core.step(action)

    def sample_action(self):
        """A uniform action (an index for discrete tasks) from dsrl's generator."""
        return self._core.sample_action()

    def summary(self):
        """The episode so far: return, return_to_reach, deadline_safe, reach_step,
        collision_step, failure_step, steps, done (the fields of `dsrl rollout --json`)."""
        return self._core.summary()

    def render(self):
        return None

    def close(self):
        pass

    task = property(lambda self: self._core.task, doc="The dsrl.Task.")
    deadline = property(lambda self: self._core.deadline, doc="The deadline T in steps.")
    reward = property(lambda self: self._core.reward, doc="The reward's name.")
    obs = property(lambda self: self._core.obs, doc="The observation's name.")
    reward_params = property(lambda self: self._core.reward_params)
    gamma = property(lambda self: self._core.gamma,
                     doc="The discount docs/SEMANTICS.md prescribes for this reward and observation.")
    t = property(lambda self: self._core.t, doc="Steps taken in this episode.")
    state = property(lambda self: self._core.state, doc="The plant state (a copy).")
    observation = property(lambda self: self._core.observation, doc="The observation (a copy).")

    def __repr__(self):
        return (f"dsrl.Env({self.task.name!r}, reward={self.reward!r}, obs={self.obs!r}, "
                f"deadline={self.deadline})")


def make_env(task, reward="ds", obs="rmdp-compact", deadline=None, *, observation_scale=None,
             **reward_params):
    """An environment: task is a built-in name, a .toml path or a dsrl.Task; reward one of ds,
    ds-pac, pbrs, episodic, distance, stl, native; obs one of plain, time, rmdp, rmdp-compact;
    deadline None for the task's; observation_scale as for dsrl.Env; reward_params reach_reward,
    fail_reward, unsafe_weight, unsafe_margin."""
    return Env(task, reward=reward, obs=obs, deadline=deadline,
               observation_scale=observation_scale, **reward_params)


def _scale_of(observation_scale):
    """observation_scale as EnvCore takes it: None or a (low, high) tuple (a run's dsrl.Policy
    gives its own)."""
    if hasattr(observation_scale, "observation_scale"):
        observation_scale = observation_scale.observation_scale
    return None if observation_scale is None else tuple(observation_scale)


def _check_name(what, value):
    if not isinstance(value, str):
        raise _dsrl.InvalidArgument(f"{what} must be a name (a str), got {type(value).__name__}")
