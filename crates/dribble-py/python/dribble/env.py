"""``DribbleEnv``: the dribbling task as a ``gymnasium.Env``."""

from __future__ import annotations

import json
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _dribble
from ._common import apply_reset_options, as_configs, as_index, as_seed, check_render_mode, config_arg

#: Lower bounds of the five observation values (spec §5.1).
OBS_LOW = np.array([-1.0, 0.0, 0.0, 0.0, 0.0], dtype=np.float64)
#: Upper bounds: angles below 360; the distance is at most about 28.3 m on the field and
#: unbounded during the race beyond the right line.
OBS_HIGH = np.array([1.0, 360.0, 360.0, 360.0, np.inf], dtype=np.float64)

def make_observation_space() -> spaces.Box:
    """``Box`` of ``[pos_y, ang_dribbler, ang_dribbler_adversary, ang_ball_adversary,
    dist_ball_adversary]``: pos_y in {-1, 0, 1}, angles in degrees [0, 360), the distance
    in metres [0, inf). float64: the values the task computes, bit for bit, so that tile
    codings and trained policies see exactly what the Rust learner sees."""
    return spaces.Box(OBS_LOW, OBS_HIGH, shape=(5,), dtype=np.float64)


def make_action_space(n: int = 5) -> spaces.Discrete:
    """``Discrete(n)``: with the study's action set (the default, ``n = 5``) 0 HoldBall,
    1 Dribble(30,5), 2 Dribble(330,5), 3 Dribble(0,5), 4 Dribble(0,10) (the study's order,
    C12); a larger set (the task's ``actions = "wide"`` or ``"long"``, 9 actions) adds its
    dribbles after these five (see ``DribbleEnv.action_names``)."""
    return spaces.Discrete(n)


class DribbleEnv(gym.Env):
    """The soccer dribbling task: one dribbler against one adversary with a fixed policy on
    a 20 m x 20 m field, one macro-action (an SMDP step) per ``step``.

    Args:
        config: the task's options as the CLI's ``[task]`` TOML table has them: a dict, the
            path of a TOML file (its ``[task]`` table, or its top-level keys), or None (the
            spec's defaults).
        render_mode: ``"rgb_array"`` (a 440 x 480 x 3 uint8 image of the field),
            ``"ansi"`` (a text picture) or None.
        test_configs: the test set of ``reset(options={"config_index": i})``: None (the
            10,000 fixed test configurations of ``dribble eval``), a
            :class:`dribble.StartConfigs` or a CSV path.
        **task: more ``[task]`` keys, merged over ``config`` (nested tables as dicts, e.g.
            ``skills={"holder_rule": True}``).

    Unknown keys and bad values raise ``ValueError`` naming the key.

    Episodes:
        * ``reset(seed=s)`` starts run ``s``: its episode 0. Each later ``reset()`` starts the
          run's next episode ``k``; episode ``k`` starts exactly as episode ``k`` of
          ``dribble train --seed s`` (its placement and noise streams). A first ``reset()``
          without a seed draws the run seed from ``self.np_random``.
        * ``reset(options={"config_index": i})`` starts configuration ``i`` of the test set
          with its own noise seed, as ``dribble eval`` does; the run's episode counter is
          not touched. ``info["tie_break_seed"]`` is the seed of ``dribble eval``'s greedy
          tie-break stream for it (see :meth:`dribble.Policy.seed`).
        * Stamina: both players are restored before run episode ``k`` when ``k`` is a
          multiple of ``stamina_restore_period`` (5), and before configuration ``i`` when
          ``i`` is; otherwise they keep the stamina this environment's last episode left.
          So configurations 0, 1, ..., n-1 played in order are exactly ``dribble eval``'s
          episodes; a configuration not at a multiple of 5 played alone starts with other
          stamina than in ``dribble eval``.
        * ``info`` of a reset: ``episode_index`` (None for a configuration),
          ``config_index`` (None for a run episode), ``noise_seed``, ``tie_break_seed``,
          ``restored``, ``dribbler_stamina``, ``adversary_stamina``.
        * ``info`` of a step: ``duration`` (cycles of this macro-action, the tau of
          gamma^tau), ``episode_cycles``, ``decision_points``, ``outcome`` (None until the
          end, then one of :data:`dribble.OUTCOMES`); at the end also ``action_counts``,
          ``dribbler_start_stamina``, ``adversary_start_stamina``.
        * Reward 0 at decision points, +1 for a win, -1 for every other outcome (the
          600-cycle limit included, unless ``timeout_mode = "Truncate"``: then reward 0 and
          ``truncated``).
    """

    metadata = {"render_modes": ["rgb_array", "ansi"], "render_fps": 10}

    def __init__(
        self,
        config: Any = None,
        *,
        render_mode: str | None = None,
        test_configs: Any = None,
        **task: Any,
    ) -> None:
        self.render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        self._core = _dribble.CoreEnv(
            config_arg(config),
            task or None,
            record=render_mode == "rgb_array",
            configs=as_configs(test_configs),
        )
        self.observation_space = make_observation_space()
        self.action_space = make_action_space(len(self._core.action_names))
        self._seeded = False

    @property
    def action_names(self) -> list[str]:
        """The names of the task's actions in index order (``"HoldBall"``,
        ``"Dribble(30,5)"``, ...)."""
        return list(self._core.action_names)

    @property
    def task(self) -> dict[str, Any]:
        """Every option of the task (defaults filled in), as a dict of ``[task]`` keys."""
        return json.loads(self._core.task_json)

    @property
    def test_configs(self) -> _dribble.StartConfigs:
        """The test set of ``options={"config_index": i}``."""
        return self._core.configs

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if seed is not None:
            seed = as_seed(seed)
        super().reset(seed=seed)
        index = apply_reset_options(options, self._core)
        if seed is not None:
            self._core.seed(seed)
            self._seeded = True
        elif not self._seeded:
            self._core.seed(int(self.np_random.integers(0, 2**63)))
            self._seeded = True
        if index is not None:
            return self._core.reset_config(as_index(index))
        return self._core.reset_run()

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        return self._core.step(action)

    def render(self) -> Any:
        if self.render_mode == "rgb_array":
            return self._core.render_rgb()
        if self.render_mode == "ansi":
            return self._core.render_ansi()
        gym.logger.warn(
            "DribbleEnv.render() without a render_mode: pass render_mode='rgb_array' or 'ansi'"
        )
        return None
