"""dsrl.VecEnv: n environments stepped together in C++, in Stable-Baselines3's VecEnv conventions
(a stable_baselines3 VecEnv when SB3 is installed)."""

import random

from . import _dsrl, spaces
from ._env import _check_name, _scale_of

try:
    from stable_baselines3.common.vec_env import VecEnv as _Base
except ImportError:
    _Base = object

import collections.abc as _abc

_abc.Sequence.register(_dsrl.VecInfos)


class VecEnv(_Base):
    """n copies of an environment, stepped together with automatic resets.

    reset() -> obs (n, obs_dim); step(actions) -> (obs, rewards, dones, infos) with
    dones = terminated | truncated. When environment i's episode ends, obs[i] is the first
    observation of its next episode and infos[i] holds terminal_observation (the last one of the
    ended episode), TimeLimit.truncated, outcome, is_success and episode = {'r': return, 'l':
    steps}; every infos[i] holds t, reached, collided, failed, deadline_safe and balance.

    No copies: obs, rewards and dones are numpy views of buffers the C++ loop writes. There are
    two sets used in turn, so the arrays of one step stay valid through the next step and are
    overwritten by the step after that; copy them (np.array(obs)) to keep them longer. infos is a
    sequence whose dicts are built when first read and then kept.

    Seeds: environment i draws its initial states and sample_actions() from its own generator;
    seed=S (or seed(S) before reset) gives it S + i, the stream of dsrl.make_env(...)
    .reset(seed=S + i). Without a seed the generators start from fresh entropy.
    """

    def __init__(self, task, n, reward="ds", obs="rmdp-compact", deadline=None, seed=None, *,
                 observation_scale=None, **reward_params):
        _check_name("reward", reward)
        _check_name("obs", obs)
        self._core = _dsrl.VecEnvCore(task, n, reward, obs, deadline, reward_params,
                                      _scale_of(observation_scale))
        observation_space = spaces.observation_space(self._core.observation_dim)
        action_space = spaces.action_space(self._core)
        self.render_mode = None
        if _Base is object:
            self.num_envs = n
            self.observation_space = observation_space
            self.action_space = action_space
        else:
            super().__init__(n, observation_space, action_space)
        self._pending_seeds = None
        self._actions = None
        self.reset_infos = [{} for _ in range(n)]
        if seed is not None:
            self.seed(seed)

    def seed(self, seed=None):
        """Environment i gets seed + i at the next reset(); None draws a base seed at random.
        Returns the seeds."""
        if seed is None:
            seed = random.randrange(2**32)
        self._pending_seeds = [seed + i for i in range(self.num_envs)]
        return list(self._pending_seeds)

    def reset(self, seed=None):
        """Starts every environment; returns the observations (n, obs_dim)."""
        if seed is not None:
            self.seed(seed)
        seeds, self._pending_seeds = self._pending_seeds, None
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return self._core.reset(seeds)

    def step(self, actions):
        """actions: (n, action_dim) float64 or float32 (or (n,) for one input), or (n,) integer
        indices for a discrete task. Returns (obs, rewards, dones, infos)."""
        return self._core.step(actions)

    def step_async(self, actions):
        self._actions = actions

    def step_wait(self):
        actions, self._actions = self._actions, None
        if actions is None:
            raise _dsrl.InvalidArgument("VecEnv.step_wait: call step_async(actions) first")
        return self._core.step(actions)

    def sample_actions(self):
        """One uniform action per environment from its generator (what dsrl's random policy
        draws), in a buffer the next call overwrites."""
        return self._core.sample_actions()

    def close(self):
        pass

    def get_attr(self, attr_name, indices=None):
        value = getattr(self, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name, value, indices=None):
        raise AttributeError(f"dsrl.VecEnv: the environments' attributes are fixed ({attr_name})")

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        raise AttributeError(f"dsrl.VecEnv: no per-environment method {method_name!r}")

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._indices(indices)]

    def get_images(self):
        return [None for _ in range(self.num_envs)]

    def _indices(self, indices):
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return indices

    observations = property(lambda self: self._core.observations,
                            doc="The last observations (the array step() returned).")
    rewards = property(lambda self: self._core.rewards)
    dones = property(lambda self: self._core.dones)
    terminated = property(lambda self: self._core.terminated)
    truncated = property(lambda self: self._core.truncated)
    task = property(lambda self: self._core.task)
    deadline = property(lambda self: self._core.deadline)
    reward = property(lambda self: self._core.reward)
    obs = property(lambda self: self._core.obs)
    gamma = property(lambda self: self._core.gamma)

    def states(self):
        """The environments' plant states, (n, state_dim) (a copy)."""
        return self._core.states()

    def __repr__(self):
        return (f"dsrl.VecEnv({self.task.name!r}, n={self.num_envs}, reward={self.reward!r}, "
                f"obs={self.obs!r}, deadline={self.deadline})")
