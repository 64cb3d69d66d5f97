# Copyright 2026 gridnav_ros developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Any Gymnasium environment as a gridnav world, and K of them as a pool.

:func:`make_gym_world` turns an environment id into a world with the one-environment
interface the pools hold (:mod:`~gridnav_ros.core.worlds.pool`): a :class:`GymWorld`
(Discrete or Box observations and actions) or, where the environment has an exact model
``env.unwrapped.P``, a :class:`TabularGymWorld` that the scorer measures against the optimum.
:func:`gym_pool` makes K of them, world ``k`` seeded ``seed + k``.  Each family's success
rule (:data:`SUCCESS_RULES`), the step limit and the seeding: docs/gymnasium.md.  Gymnasium
is imported with this module only: the rest of the core never needs it.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from ..base.errors import ConfigError
from .mdp import TabularMDP, optimal_steps
from .pool import WorldPool
from .rewards import Event

DEFAULT_MAX_STEPS = 1000


# ------------------------------------------------------------ success rules

@dataclass(frozen=True)
class SuccessRule:
    """When does a step end the episode as a success?

    ``kind``: ``positive`` (terminated, reward > 0), ``terminated`` (any
    termination), ``threshold`` (terminated, reward >= ``threshold``),
    ``survive`` (truncated by the step limit without terminating), ``events``
    (trust ``info["event"]``, gridnav's own envs).  A step with reward <=
    ``cliff_reward`` (when set) is reported as a cliff.
    """

    kind: str = "positive"
    threshold: float = 0.0
    cliff_reward: float | None = None

    def success(self, reward: float, terminated: bool, truncated: bool) -> bool:
        if self.kind == "survive":
            return truncated and not terminated
        if not terminated:
            return False
        if self.kind == "terminated":
            return True
        if self.kind == "threshold":
            return reward >= self.threshold
        return reward > 0

    def describe(self) -> str:
        return {"positive": "terminated with reward > 0", "terminated": "terminated",
                "threshold": f"terminated with reward >= {self.threshold:g}",
                "survive": "reached the step limit without terminating",
                "events": "the environment's own info['event']"}[self.kind]


#: environment family (the id without namespace and version) -> rule
SUCCESS_RULES: dict[str, SuccessRule] = {
    "FrozenLake": SuccessRule("positive"),
    "FrozenLake8x8": SuccessRule("positive"),
    "CliffWalking": SuccessRule("terminated", cliff_reward=-100.0),
    "CliffWalkingSlippery": SuccessRule("terminated", cliff_reward=-100.0),
    "Taxi": SuccessRule("threshold", threshold=20.0),
    "CartPole": SuccessRule("survive"),
    "MountainCar": SuccessRule("terminated"),
    "Acrobot": SuccessRule("terminated"),
}


def parse_success(spec: str | SuccessRule | None, env_id: str) -> SuccessRule:
    """The success rule for ``env_id``: ``spec`` if given, else its family's, else ``positive``."""
    if isinstance(spec, SuccessRule):
        return spec
    if spec is None:
        try:
            ns, name, _ = gymnasium.envs.registration.parse_env_id(env_id.split(":")[-1])
        except gymnasium.error.Error:
            raise ConfigError(f"malformed Gymnasium id {env_id!r} (expected [namespace/]Name-vN)") from None
        if ns == "gridnav":
            return SuccessRule("events")
        return SUCCESS_RULES.get(name, SuccessRule("positive"))
    text = str(spec).strip()
    if text in ("positive", "terminated", "survive", "events"):
        return SuccessRule(text)
    if text.startswith("reward>="):
        try:
            return SuccessRule("threshold", threshold=float(text[len("reward>="):]))
        except ValueError:
            pass
    raise ConfigError(f"unknown success rule {spec!r} (choose from positive, terminated, survive, "
                      f"events, reward>=X)")


# ------------------------------------------------------------------ worlds

class GymWorld:
    """A Gymnasium environment seen as a gridnav world.

    ``reset()`` returns ``(state, info)``; ``step(a)`` returns Gymnasium's
    5-tuple with ``info["event"]`` set (see the module docstring).  A Discrete
    observation is an integer state (``n_states``), a Box one a float32 vector
    (``obs_dim``); a Discrete action space gives ``n_actions``, a Box one
    ``continuous`` actions within ``action_low``/``action_high``.
    """

    def __init__(self, env: gymnasium.Env, *, name: str, seed: int | None = None,
                 success: SuccessRule | None = None) -> None:
        self.env = env
        self.name = name
        self.success_rule = success or SuccessRule("positive")
        self.max_steps = _time_limit(env)
        self._seed = seed
        self._last_obs: Any = None
        self.steps = 0
        obs_space, act_space = env.observation_space, env.action_space
        if isinstance(obs_space, spaces.Discrete):
            self.n_states = int(obs_space.n)
            self._offset = int(getattr(obs_space, "start", 0))
        elif isinstance(obs_space, spaces.Box):
            self.obs_dim = int(np.prod(obs_space.shape))
        else:
            raise ConfigError(f"environment {name!r} has observation space {obs_space}; gridnav agents take "
                              "Discrete or Box observations")
        self.continuous = isinstance(act_space, spaces.Box)
        if self.continuous:
            self.action_low = tuple(float(v) for v in np.asarray(act_space.low, dtype=np.float64).reshape(-1))
            self.action_high = tuple(float(v) for v in np.asarray(act_space.high, dtype=np.float64).reshape(-1))
        elif isinstance(act_space, spaces.Discrete):
            self.n_actions = int(act_space.n)
        else:
            raise ConfigError(f"environment {name!r} has action space {act_space}; gridnav agents take Discrete "
                              "or Box actions")
        act_space.seed(seed)

    def reseed(self, seed: int | None) -> None:
        """The next reset seeds the environment with ``seed`` (as its first one did; None: it draws from
        :attr:`np_random` as it is, a resumed run's restored generator).
        """
        self._seed = seed

    @property
    def np_random(self) -> np.random.Generator:
        """The generator the environment's unseeded resets draw from (Gymnasium's ``np_random``)."""
        return self.env.unwrapped.np_random

    @property
    def vector(self) -> bool:
        """Whether observations are vectors (a Box space), not integer states."""
        return hasattr(self, "obs_dim")

    def _obs(self, obs):
        if self.vector:
            return np.asarray(obs, dtype=np.float32).reshape(-1)
        return int(obs) - self._offset

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode (the first one with the world's seed)."""
        if seed is None and self._seed is not None:
            seed, self._seed = self._seed, None
        obs, info = self.env.reset(seed=seed, options=options)
        self._last_obs = self._obs(obs)
        self.steps = 0
        return self._last_obs, dict(info)

    def step(self, action):
        a = np.asarray(action, dtype=np.float32) if self.continuous else int(action)
        obs, reward, terminated, truncated, info = self.env.step(a)
        obs = self._obs(obs)
        reward, terminated, truncated = float(reward), bool(terminated), bool(truncated)
        info = dict(info)
        info["event"] = self._event(obs, reward, terminated, truncated, info)
        self._last_obs = obs
        self.steps += 1
        return obs, reward, terminated, truncated, info

    def _event(self, obs, reward: float, terminated: bool, truncated: bool, info: dict) -> Event:
        rule = self.success_rule
        if rule.kind == "events" and "event" in info:
            return Event(info["event"])
        if rule.success(reward, terminated, truncated):
            return Event.GOAL
        if terminated:
            return Event.HOLE
        if rule.cliff_reward is not None and reward <= rule.cliff_reward:
            return Event.CLIFF
        if not self.vector and obs == self._last_obs:
            return Event.COLLISION
        return Event.MOVE

    def render(self):
        return self.env.render()

    def close(self) -> None:
        self.env.close()


class TabularGymWorld(GymWorld):
    """A :class:`GymWorld` whose environment exposes its model ``unwrapped.P``.

    Adds what :class:`~gridnav_ros.core.records.metrics.PolicyScorer` needs:
    ``mdp()``, ``start_state`` (the most likely reset state; Taxi resets
    uniformly over ``start_states()``, so its score is from that one state),
    ``is_goal(s)`` (``s`` is the end of a successful terminating transition
    of the model) and ``optimal_steps()``.
    """

    def __init__(self, env: gymnasium.Env, **kwargs) -> None:
        super().__init__(env, **kwargs)
        self._mdp = mdp_from_P(env.unwrapped.P, self.n_states, self.n_actions)
        self._goals = self._goal_states()
        self._initial = _initial_distribution(env, self.n_states)

    def mdp(self) -> TabularMDP:
        """The environment's exact model, from ``unwrapped.P``."""
        return self._mdp

    @property
    def start_state(self) -> int:
        return int(np.argmax(self._initial))

    def start_states(self) -> list[int]:
        return [int(s) for s in np.flatnonzero(self._initial > 0)]

    def is_goal(self, state: int) -> bool:
        return int(state) in self._goals

    def optimal_steps(self, start: int | None = None) -> int | None:
        return optimal_steps(self, start)

    def _goal_states(self) -> frozenset[int]:
        m, rule = self._mdp, self.success_rule
        goals = set()
        for s, a, k in zip(*np.nonzero((m.prob > 0) & m.terminal)):
            s2 = int(m.next_state[s, a, k])
            if rule.kind == "events":
                if self.env.unwrapped.is_goal(s2):
                    goals.add(s2)
            elif rule.success(float(m.reward[s, a, k]), True, False):
                goals.add(s2)
        return frozenset(goals)


def mdp_from_P(P: dict, n_states: int, n_actions: int) -> TabularMDP:
    """A :class:`TabularMDP` from Gymnasium's toy-text model ``P[s][a] = [(p, s2, r, done), ...]``."""
    return TabularMDP.from_outcomes([[P[s][a] for a in range(n_actions)] for s in range(n_states)])


def _time_limit(env: gymnasium.Env) -> int | None:
    spec = getattr(env, "spec", None)
    return None if spec is None or spec.max_episode_steps is None else int(spec.max_episode_steps)


def _initial_distribution(env: gymnasium.Env, n_states: int) -> np.ndarray:
    u = env.unwrapped
    for attr in ("initial_state_distrib", "initial_state_distribution"):
        d = getattr(u, attr, None)
        if callable(d):
            d = d()
        if d is not None:
            return np.asarray(d, dtype=np.float64).reshape(n_states)
    start = getattr(u, "start_state_index", None)
    if start is None:
        start, _ = env.reset(seed=0)
    dist = np.zeros(n_states)
    dist[int(start)] = 1.0
    return dist


def _import_prefix(env_id: str) -> str:
    """Handle Gymnasium's ``module:EnvId`` form: import ``module``, return ``EnvId``."""
    if ":" not in env_id:
        return env_id
    module, _, bare = env_id.partition(":")
    try:
        importlib.import_module(module)
    except ImportError as exc:
        raise ConfigError(f"cannot import {module!r} for environment {env_id!r}: {exc}") from None
    return bare


def gym_spec(env_id: str, max_steps: int | None = None):
    """``(id, spec)`` of a Gymnasium id (gridnav's own registered, a ``module:`` prefix imported);
    ConfigError for an unknown id or a ``max_steps`` below 1.
    """
    importlib.import_module("gridnav_ros.gym")      # registers the gridnav/ ids (by name: a layer above)
    env_id = _import_prefix(env_id)
    if max_steps is not None and int(max_steps) < 1:
        raise ConfigError(f"max_steps={max_steps!r} must be at least 1")
    try:
        return env_id, gymnasium.spec(env_id)
    except gymnasium.error.Error as exc:
        raise ConfigError(f"unknown Gymnasium environment {env_id!r} ({str(exc).splitlines()[0]})") from None


def make_env(env_id: str, kwargs: dict[str, Any]) -> gymnasium.Env:
    """``gymnasium.make(env_id, **kwargs)``; a bad option is a ConfigError naming it."""
    try:
        return gymnasium.make(env_id, **kwargs)
    except TypeError as exc:
        raise ConfigError(f"bad option for {env_id!r}: {exc}") from None


def make_gym_world(env_id: str, seed: int | None = None, max_steps: int | None = None,
                   success: str | SuccessRule | None = None, **env_kwargs: Any) -> GymWorld:
    """Build a world from a Gymnasium id (``FrozenLake-v1``, ``gridnav/Maze25-v0``, ...).

    ``env_kwargs`` go to ``gymnasium.make`` (e.g. ``is_slippery=False``);
    ``max_steps`` sets its ``TimeLimit`` (default: the env's own, or
    1000); ``success`` overrides the success rule.  Raises
    :class:`~gridnav_ros.core.base.errors.ConfigError` for an unknown id or
    unsupported spaces.
    """
    env_id, spec = gym_spec(env_id, max_steps)
    rule = parse_success(success, env_id)
    limit = max_steps or spec.max_episode_steps or (None if rule.kind == "events" else DEFAULT_MAX_STEPS)
    kwargs = dict(env_kwargs)
    if rule.kind == "events":
        if max_steps is not None:
            kwargs["max_steps"] = int(max_steps)       # gridnav envs truncate themselves
        kwargs["max_episode_steps"] = -1               # ... with no TimeLimit over them (their spec's is for others)
    elif limit is not None:
        kwargs["max_episode_steps"] = int(limit)
    env = make_env(env_id, kwargs)
    if rule.kind == "events":
        tabular = hasattr(env.unwrapped, "P")       # the grid worlds; the laser navigation worlds have no model
        world = (TabularGymWorld if tabular else GymWorld)(env, name=env_id, seed=seed, success=rule)
        world.max_steps = env.unwrapped.world.max_steps if tabular else env.unwrapped.max_steps
        return world
    if hasattr(env.unwrapped, "P") and isinstance(env.observation_space, spaces.Discrete) \
            and isinstance(env.action_space, spaces.Discrete):
        return TabularGymWorld(env, name=env_id, seed=seed, success=rule)
    return GymWorld(env, name=env_id, seed=seed, success=rule)


def gym_pool(env_id: str, num_envs: int, seed: int = 0, max_steps: int | None = None,
             success: str | SuccessRule | None = None, **env_kwargs: Any) -> WorldPool:
    """``num_envs`` worlds of ``env_id`` as a pool (:class:`~gridnav_ros.core.worlds.pool.WorldPool`);
    world ``k`` seeded ``seed + k`` at its first reset, continuing its own generator afterwards.
    """
    return WorldPool([make_gym_world(env_id, seed=seed + k, max_steps=max_steps, success=success, **env_kwargs)
                      for k in range(int(num_envs))], name=env_id)
