"""``load_policy``: a ``weights.bin`` of ``dribble train`` as a greedy policy."""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np

from . import _dribble
from ._common import as_seed

StartConfigs = _dribble.StartConfigs


def _obs(obs: Any) -> np.ndarray:
    a = np.asarray(obs)
    if a.dtype.kind not in "fiu":
        raise ValueError(f"an observation must hold real numbers, got dtype {a.dtype}")
    a = np.ascontiguousarray(a, dtype=np.float64)
    if a.shape != (5,):
        raise ValueError(f"an observation has shape (5,), got {a.shape}")
    return a


def _configs(configs: Any, count: int | None) -> StartConfigs:
    c = StartConfigs.test_v1() if configs is None else configs
    if isinstance(c, (str, os.PathLike)):
        c = StartConfigs.from_csv(os.fspath(c))
    if not isinstance(c, StartConfigs):
        raise TypeError("configs must be None, a dribble.StartConfigs or a CSV path")
    return c if count is None else c.head(int(count))


class Policy:
    """The greedy policy of a trained dribbler: ``policy(obs)`` is the action with the
    highest Q, ties broken by the policy's own generator (:meth:`seed`).

    To replay ``dribble eval`` exactly, seed it per test configuration with the
    ``tie_break_seed`` of the reset's ``info``::

        obs, info = env.reset(options={"config_index": i})
        policy.seed(info["tie_break_seed"])
    """

    def __init__(self, core: Any) -> None:
        self._core = core

    def __call__(self, obs: Any) -> int:
        return self._core.act(_obs(obs))

    act = __call__

    def q_values(self, obs: Any) -> np.ndarray:
        """Q(obs, a) of the five actions (float64). A tile the training never saw has
        weight 0."""
        return self._core.q_values(_obs(obs))

    def seed(self, seed: int) -> None:
        """Reseeds the tie-break generator (a Pcg64Mcg, as in ``dribble eval``)."""
        self._core.seed(as_seed(seed))

    @property
    def task(self) -> dict[str, Any]:
        """The task the weights were trained on (``[task]`` keys): pass it to
        ``DribbleEnv(config=policy.task)``."""
        return json.loads(self._core.task_json)

    @property
    def variant(self) -> str:
        """``"5d"`` or ``"1d"``."""
        return self._core.variant

    @property
    def tiles(self) -> int:
        """Tiles in the policy's table."""
        return self._core.tiles

    def episodes(self, configs: Any = None, count: int | None = None) -> dict[str, Any]:
        """``dribble eval``'s episodes one by one, computed in Rust: the first ``count``
        configurations of ``configs`` (default: the 10,000 fixed ones) in order, on the
        policy's task. Returns ``outcome`` (a list of codes), ``cycles`` and
        ``decision_points`` (arrays)."""
        return self._core.episodes(_configs(configs, count))

    def evaluate(
        self,
        configs: Any = None,
        count: int | None = None,
        *,
        restore_every_episode: bool = False,
        threads: int = 1,
    ) -> dict[str, Any]:
        """``dribble eval`` itself: ``win_rate``, ``timeout_rate``, ``episodes``, ``wins``,
        ``outcomes`` and ``mean_cycles``, as ``dribble eval --json`` prints them."""
        c = _configs(configs, count)
        r = json.loads(self._core.evaluate(c, bool(restore_every_episode), int(threads)))
        n = r["episodes"]
        r["win_rate"] = r["outcomes"]["win"] / n if n else 0.0
        r["timeout_rate"] = r["outcomes"]["timeout"] / n if n else 0.0
        return r


def load_policy(path: str | os.PathLike) -> Policy:
    """Loads a ``weights.bin`` written by ``dribble train`` (or ``dribble reproduce``).

    Raises ``FileNotFoundError`` for a missing file and ``ValueError`` for a damaged or
    foreign one."""
    p = os.fspath(path)
    if not os.path.exists(p):
        raise FileNotFoundError(f"no weights file at {p}")
    return Policy(_dribble.CorePolicy.load(p))
