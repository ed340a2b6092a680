"""``DribbleVectorEnv``: N dribbling tasks stepped in one Rust call."""

from __future__ import annotations

import json
import os
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from . import _dribble
from ._common import apply_reset_options, as_configs, as_index, as_seed, check_render_mode, config_arg
from .env import make_action_space, make_observation_space

class DribbleVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` dribbling tasks stepped together in Rust, the GIL released, over
    ``threads`` worker threads (1: in the calling thread; None: one per core). The result
    does not depend on the thread count.

    Autoreset: Gymnasium 1.x's next-step mode (``metadata["autoreset_mode"] ==
    AutoresetMode.NEXT_STEP``): the step after the one that ended an environment's episode
    resets that environment to its run's next episode and ignores its action; that step
    returns the new first observation with reward 0, ``terminated = truncated = False`` and
    ``info["autoreset"]`` True for it.

    Seeding: ``reset(seed=s)`` gives environment ``i`` run seed ``s + i`` (a list gives one
    seed each), so environment ``i`` plays exactly the episodes of a
    :class:`dribble.DribbleEnv` reset with ``seed=s + i`` and then ``reset()`` after each
    end.

    Options of ``reset``: ``config_index`` (an integer for every environment, or a
    sequence with one per environment, -1 or None for a run episode) and
    ``test_configs`` (as for :class:`dribble.DribbleEnv`).

    ``info`` holds numpy arrays (with Gymnasium's ``_key`` masks): after a step
    ``duration``, ``episode_cycles``, ``decision_points``, ``outcome`` (index in
    :data:`dribble.OUTCOMES`, -1 while running; ``_outcome`` marks the environments whose
    episode ended), ``autoreset``; after a reset ``episode_index``, ``config_index``,
    ``noise_seed``, ``tie_break_seed``, ``restored``.
    """

    metadata = {
        "autoreset_mode": AutoresetMode.NEXT_STEP,
        "render_modes": ["rgb_array", "ansi"],
        "render_fps": 10,
    }

    def __init__(
        self,
        num_envs: int = 1,
        config: Any = None,
        *,
        threads: int | None = 1,
        render_mode: str | None = None,
        test_configs: Any = None,
        **task: Any,
    ) -> None:
        n = as_index(num_envs, "num_envs")
        if n < 1:
            raise ValueError(f"num_envs must be at least 1, got {n}")
        t = (os.cpu_count() or 1) if threads is None else as_index(threads, "threads")
        if t < 1:
            raise ValueError(f"threads must be at least 1, got {t}")
        self.render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        self._core = _dribble.CoreVecEnv(
            n,
            t,
            config_arg(config),
            task or None,
            as_configs(test_configs),
            record=render_mode == "rgb_array",
        )
        self.num_envs = n
        self.single_observation_space = make_observation_space()
        self.single_action_space = make_action_space(len(self._core.action_names))
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        self._seeded = False

    @property
    def action_names(self) -> list[str]:
        """The names of the task's actions in index order."""
        return list(self._core.action_names)

    @property
    def threads(self) -> int:
        """Worker threads."""
        return self._core.threads

    @property
    def task(self) -> dict[str, Any]:
        """Every option of the task, as a dict of ``[task]`` keys."""
        return json.loads(self._core.task_json)

    def _seeds(self, seed: Any) -> list[int] | None:
        if seed is None:
            if self._seeded:
                return None
            rng = self.np_random
            return [int(s) for s in rng.integers(0, 2**63, size=self.num_envs)]
        if isinstance(seed, (list, tuple, np.ndarray)):
            if len(seed) != self.num_envs:
                raise ValueError(f"expected {self.num_envs} seeds, got {len(seed)}")
            return [as_seed(s) for s in seed]
        s = as_seed(seed)
        if s + self.num_envs > 2**64:
            raise ValueError(f"seed + num_envs must stay below 2**64, got seed {s}")
        return [s + i for i in range(self.num_envs)]

    def reset(
        self, *, seed: Any = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        seeds = self._seeds(seed)
        super().reset(seed=as_seed(seed) if seed is not None and np.ndim(seed) == 0 else None)
        ci = apply_reset_options(options, self._core)
        indices = None
        if ci is not None:
            if np.ndim(ci) == 0:
                ci = [ci] * self.num_envs
            if len(ci) != self.num_envs:
                raise ValueError(f"expected {self.num_envs} config indices, got {len(ci)}")
            indices = [None if i is None or as_index(i) < 0 else as_index(i) for i in ci]
        obs, info = self._core.reset(seeds, indices)
        if seeds is not None:
            self._seeded = True
        return obs, info

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        a = np.asarray(actions)
        if a.dtype.kind not in "iu":
            raise ValueError(f"actions must be integers in 0..=4, got dtype {a.dtype}")
        if a.shape != (self.num_envs,):
            raise ValueError(f"actions must have shape ({self.num_envs},), got {a.shape}")
        return self._core.step(np.ascontiguousarray(a, dtype=np.int64))

    def render(self) -> tuple[Any, ...] | None:
        if self.render_mode == "rgb_array":
            return tuple(self._core.render_rgb(i) for i in range(self.num_envs))
        if self.render_mode == "ansi":
            return tuple(self._core.render_ansi(i) for i in range(self.num_envs))
        return None
