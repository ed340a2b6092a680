"""``KanervaCoder``: the project's Kanerva coder (crate ``kanerva``) for Python."""

from __future__ import annotations

import operator
import os
from typing import Any, Sequence

import numpy as np

from . import _dribble
from ._common import as_seed
from .tiles import _reals

# The names the Rust crate parses (`Norm::ALL`, `Search::ALL`), checked here to raise before the native call.
_NORMS: tuple[str, ...] = tuple(_dribble.KANERVA_NORMS)
_SEARCHES: tuple[str, ...] = tuple(_dribble.KANERVA_SEARCHES)


def _count(value: Any, name: str, low: int, high: int) -> int:
    try:
        v = operator.index(value)
    except TypeError:
        raise TypeError(f"{name} must be an integer, got {type(value).__name__}") from None
    if not low <= v <= high:
        raise ValueError(f"{name} must be an integer in [{low}, {high}], got {v}")
    return v


def _bounds(low: Any, high: Any, wrap: Any) -> tuple[list[float], list[float], list[bool]]:
    lo = _reals(low, "low")
    hi = _reals(high, "high")
    if lo.ndim != 1 or lo.shape != hi.shape or lo.size == 0:
        raise ValueError(f"low and high must be 1-D with one value per variable, got shapes {lo.shape} and {hi.shape}")
    w = np.asarray(wrap)
    if w.dtype != bool:
        raise TypeError(f"wrap must be a bool or one bool per variable, got dtype {w.dtype}")
    if w.ndim > 1 or (w.ndim == 1 and w.shape != lo.shape):
        raise ValueError(f"wrap must be a bool or {lo.size} bools, got shape {w.shape}")
    return lo.tolist(), hi.tolist(), np.broadcast_to(w, lo.shape).tolist()


def _activation(k: Any, radius: Any) -> tuple[int | None, float | None]:
    if k is None and radius is None:
        raise ValueError("give k (the k nearest prototypes), radius, or both (the k nearest within the radius)")
    kk = None if k is None else _count(k, "k", 1, 2**32 - 1)
    if radius is None:
        return kk, None
    if isinstance(radius, (bool, np.bool_)) or not isinstance(radius, (int, float, np.integer, np.floating)):
        raise TypeError(f"radius must be a real number, got {type(radius).__name__}")
    return kk, float(radius)


def _options(norm: str, search: str, state_memory: Any) -> tuple[str, str, int]:
    if norm not in _NORMS:
        raise ValueError(f"norm must be one of {list(_NORMS)}, got {norm!r}")
    if search not in _SEARCHES:
        raise ValueError(f"search must be one of {list(_SEARCHES)}, got {search!r}")
    return norm, search, _count(state_memory, "state_memory", 0, 2**32 - 1)


class KanervaCoder:
    """A Kanerva coder (sparse distributed memory features): ``prototypes`` points in the
    state space, and for each state the ascending indices of the prototypes near it.

    Args:
        low, high: the bounds of each variable. A variable is scaled to [0, 1] by its range
            (values outside are clamped) so that a radius or a ``k`` means the same fraction
            of every variable's range; to make a variable count more, give it a smaller range.
        prototypes: the number of prototypes (the number of weights a learner needs), at most
            2**24.
        k: activate the ``k`` nearest prototypes (exactly ``k`` features); or
        radius: activate every prototype within ``radius`` (in unit-cube units: 0.1 is a
            tenth of every range), or the single nearest one when none is that close, so a
            state never has zero features. With both ``k`` and ``radius``: the ``k`` nearest
            of the prototypes within ``radius`` (between 1 and ``k`` features; the single
            nearest when none is that close).
        wrap: per variable (or for all), whether it wraps around with period
            ``high - low`` (angles: ``low=0, high=360``; 350 and 10 degrees are 20 apart).
        norm: ``"linf"`` (the default: a radius is a hypercube, the analogue of a tile),
            ``"l1"`` or ``"l2"``.
        search: ``"auto"``, ``"plain"``, ``"scan"``, ``"window"`` or ``"tree"``: the speed
            only; every search gives the plain scan's answer, ties included.
        seed: the placement seed: prototype ``i`` takes the ``i``-th group of uniform draws
            of ``Pcg64Mcg::seed_from_u64(seed)``, as the Rust crate's ``Builder::uniform``
            with that generator, so the same seed gives the same prototypes, bit for bit.
        state_memory: recent states :meth:`visit` remembers for :meth:`adapt`.

    Ties go to the lower index. :meth:`at_states` puts the prototypes at given states.
    NaN, infinities and wrong shapes raise ``ValueError``, values of the wrong type
    ``TypeError``. Coders pickle (with their visit counts) and :meth:`save` /
    :meth:`load` to a checked file.
    """

    def __init__(
        self,
        low: Sequence[float],
        high: Sequence[float],
        prototypes: int = 1000,
        *,
        k: int | None = None,
        radius: float | None = None,
        wrap: Sequence[bool] | bool = False,
        norm: str = "linf",
        search: str = "auto",
        seed: int = 0,
        state_memory: int = 1024,
    ) -> None:
        lo, hi, w = _bounds(low, high, wrap)
        kk, r = _activation(k, radius)
        n = _count(prototypes, "prototypes", 1, 2**24)
        nm, se, mem = _options(norm, search, state_memory)
        self._core = _dribble.CoreKanerva.uniform(lo, hi, w, n, kk, r, nm, se, mem, as_seed(seed))

    @classmethod
    def _wrap(cls, core: Any) -> "KanervaCoder":
        c = cls.__new__(cls)
        c._core = core
        return c

    @classmethod
    def at_states(
        cls,
        states: Any,
        low: Sequence[float],
        high: Sequence[float],
        *,
        k: int | None = None,
        radius: float | None = None,
        wrap: Sequence[bool] | bool = False,
        norm: str = "linf",
        search: str = "auto",
        state_memory: int = 1024,
    ) -> "KanervaCoder":
        """A coder whose prototype ``i`` is ``states[i]`` (an ``(n, dims)`` array in the
        variables' units, scaled and clamped or wrapped like a state)."""
        lo, hi, w = _bounds(low, high, wrap)
        kk, r = _activation(k, radius)
        nm, se, mem = _options(norm, search, state_memory)
        s = _reals(states, "states")
        if s.ndim != 2 or s.shape[1] != len(lo) or s.shape[0] == 0:
            raise ValueError(f"states must have shape (n, {len(lo)}) with n >= 1, got {s.shape}")
        return cls._wrap(_dribble.CoreKanerva.at_states(lo, hi, w, kk, r, nm, se, mem, s))

    # -- properties

    @property
    def dims(self) -> int:
        """Values per point."""
        return self._core.dims

    @property
    def num_prototypes(self) -> int:
        """The number of prototypes: every index is below it."""
        return self._core.num_prototypes

    @property
    def size(self) -> int:
        """The number of weights a learner needs (the number of prototypes)."""
        return self._core.num_prototypes

    @property
    def num_active(self) -> int | None:
        """Active prototypes per point: ``k``, or None with a radius (it varies)."""
        return self._core.k if self._core.radius is None else None

    @property
    def k(self) -> int | None:
        return self._core.k

    @property
    def radius(self) -> float | None:
        return self._core.radius

    @property
    def norm(self) -> str:
        return self._core.norm

    @property
    def search(self) -> str:
        """The search asked for (``"auto"`` unless chosen); :attr:`effective_search` is the
        one used."""
        return self._core.search

    @property
    def effective_search(self) -> str:
        return self._core.effective_search

    @property
    def seed(self) -> int | None:
        """The placement seed (None for :meth:`at_states`)."""
        return self._core.seed

    @property
    def low(self) -> np.ndarray:
        return np.array(self._core.low)

    @property
    def high(self) -> np.ndarray:
        return np.array(self._core.high)

    @property
    def wrap(self) -> np.ndarray:
        return np.array(self._core.wrap, dtype=bool)

    @property
    def prototypes(self) -> np.ndarray:
        """The prototypes in the variables' units, ``(num_prototypes, dims)`` float64."""
        return self._core.prototypes

    @property
    def unit_prototypes(self) -> np.ndarray:
        """The prototypes' unit-cube coordinates, as the coder stores them (float32)."""
        return self._core.unit_prototypes

    @property
    def visit_counts(self) -> np.ndarray:
        """Per prototype, how often it was active in :meth:`visit` since the coder was
        built, :meth:`reset_visits` or :meth:`adapt` (uint64)."""
        return self._core.visit_counts

    @property
    def remembered_states(self) -> int:
        return self._core.remembered_states

    def __len__(self) -> int:
        return self.size

    def __repr__(self) -> str:
        act = ", ".join(f"{n}={v}" for n, v in (("k", self.k), ("radius", self.radius)) if v is not None)
        return (
            f"KanervaCoder(dims={self.dims}, prototypes={self.num_prototypes}, {act}, "
            f"norm={self.norm!r}, search={self.effective_search!r}, seed={self.seed})"
        )

    # -- coding

    def _point(self, x: Any) -> np.ndarray:
        fast = type(x) is np.ndarray and x.dtype == np.float64 and x.flags.c_contiguous
        a = x if fast else _reals(x, "x")
        if a.shape != (self._core.dims,):
            raise ValueError(f"x must have shape ({self.dims},), got {a.shape}")
        return a

    def _rows(self, x: Any) -> np.ndarray:
        a = _reals(x, "x")
        if a.ndim != 2 or a.shape[1] != self.dims:
            raise ValueError(f"x must have shape (n, {self.dims}), got {a.shape}")
        return a

    def indices(self, x: Any) -> np.ndarray:
        """The active prototypes of one point: ascending, distinct uint32 indices."""
        return self._core.indices(self._point(x))

    __call__ = indices

    def _batch(self, x: Any, visit: bool) -> Any:
        a = self._rows(x)
        flat, offsets = self._core.batch(a, visit)
        if self.num_active is not None:
            return flat.reshape(a.shape[0], self.num_active)
        return np.split(flat, offsets[1:-1].astype(np.intp))

    def indices_batch(self, x: Any) -> Any:
        """The active prototypes of ``n`` points, an ``(n, dims)`` array: with ``k``, an
        ``(n, k)`` uint32 array; with a radius, a list of ``n`` uint32 arrays (their lengths
        differ). A bad row raises ``ValueError`` naming the row."""
        return self._batch(x, False)

    def visit(self, x: Any) -> np.ndarray:
        """:meth:`indices`, counting one visit of each active prototype and remembering the
        state for :meth:`adapt`."""
        return self._core.visit(self._point(x))

    def visit_batch(self, x: Any) -> Any:
        """:meth:`visit` of each row, in order (as :meth:`indices_batch` returns them); when
        a row fails, the rows before it keep their visits."""
        return self._batch(x, True)

    def record_visits(self, indices: Any) -> None:
        """Counts one visit of each prototype in ``indices`` (no state is remembered)."""
        a = np.asarray(indices)
        if a.dtype.kind not in "iu":
            raise TypeError(f"indices must be integers, got dtype {a.dtype}")
        if a.ndim != 1:
            raise ValueError(f"indices must be 1-D, got shape {a.shape}")
        if a.size and (a.min() < 0 or a.max() >= self.num_prototypes):
            raise ValueError(f"indices must be in [0, {self.num_prototypes}), got {a.min()}..{a.max()}")
        self._core.record_visits(np.ascontiguousarray(a, dtype=np.uint32))

    def reset_visits(self) -> None:
        """Zero visit counts, no remembered state."""
        self._core.reset_visits()

    def adapt(
        self,
        *,
        seed: int,
        rare_visits: int = 0,
        max_fraction: float = 0.1,
        to_states_fraction: float = 0.5,
        spread: float = 0.05,
    ) -> dict[str, Any]:
        """Moves rarely visited prototypes to where the visits are (the Rust crate's
        ``KanervaCoder::adapt`` with ``Pcg64Mcg::seed_from_u64(seed)``), keeping their number,
        then resets the visits. Returns ``moved`` (the indices whose weights a learner should
        reset, uint32), ``to_states`` and ``splits``."""
        moved, to_states, splits = self._core.adapt(
            _count(rare_visits, "rare_visits", 0, 2**64 - 1),
            float(max_fraction),
            float(to_states_fraction),
            float(spread),
            as_seed(seed),
        )
        return {"moved": moved, "to_states": to_states, "splits": splits}

    # -- saving

    def to_bytes(self) -> bytes:
        """The coder (prototypes, visits, remembered states) as a checked container."""
        return self._core.to_bytes()

    @classmethod
    def from_bytes(cls, data: bytes) -> "KanervaCoder":
        """A coder from :meth:`to_bytes` (damaged data raises ``ValueError``)."""
        return cls._wrap(_dribble.CoreKanerva.from_bytes(bytes(data)))

    def save(self, path: str | os.PathLike) -> None:
        """Writes the coder to ``path``, atomically."""
        self._core.save(os.fspath(path))

    @classmethod
    def load(cls, path: str | os.PathLike) -> "KanervaCoder":
        """Reads a coder written by :meth:`save`."""
        return cls._wrap(_dribble.CoreKanerva.load(os.fspath(path)))

    def __reduce__(self) -> Any:
        return (_restore, (self.to_bytes(),))


def _restore(data: bytes) -> KanervaCoder:
    return KanervaCoder.from_bytes(data)
