"""Argument checks shared by the environment classes."""

from __future__ import annotations

import operator
import os
from typing import Any

from ._dribble import StartConfigs

SEED_LIMIT = 2**64


def as_seed(seed: Any, name: str = "seed") -> int:
    """A run seed: an integer in [0, 2**64)."""
    try:
        s = operator.index(seed)
    except TypeError:
        raise ValueError(f"{name} must be an integer in [0, 2**64), got {seed!r}") from None
    if not 0 <= s < SEED_LIMIT:
        raise ValueError(f"{name} must be an integer in [0, 2**64), got {s}")
    return s


def as_index(value: Any, name: str = "config_index") -> int:
    """A configuration index (its range is checked against the test set in Rust)."""
    try:
        return operator.index(value)
    except TypeError:
        raise ValueError(f"{name} must be an integer, got {value!r}") from None


def as_configs(value: Any) -> StartConfigs | None:
    """A test set: ``None`` (the 10,000 fixed configurations), a :class:`StartConfigs` or
    the path of a CSV file (``index,adv_x,adv_y,adv_body_deg,drib_x,drib_y,noise_seed``)."""
    if value is None or isinstance(value, StartConfigs):
        return value
    if isinstance(value, (str, os.PathLike)):
        return StartConfigs.from_csv(os.fspath(value))
    raise TypeError(
        f"test_configs must be None, a dribble.StartConfigs or a CSV path, got {type(value).__name__}"
    )


def config_arg(config: Any) -> Any:
    """The ``config`` argument: None, a dict of ``[task]`` keys, or a TOML file path."""
    if isinstance(config, os.PathLike):
        return os.fspath(config)
    return config


RESET_OPTIONS = {"config_index", "test_configs"}


def apply_reset_options(options: dict[str, Any] | None, core: Any) -> Any:
    """Checks the options of ``reset``, installs ``test_configs`` in ``core`` and returns
    ``config_index`` (or None)."""
    options = options or {}
    unknown = set(options) - RESET_OPTIONS
    if unknown:
        raise ValueError(
            f"unknown reset option(s) {sorted(unknown)}; the options are {sorted(RESET_OPTIONS)}"
        )
    if "test_configs" in options:
        configs = as_configs(options["test_configs"])
        core.set_configs(configs if configs is not None else StartConfigs.test_v1())
    return options.get("config_index")


def check_render_mode(mode: str | None, modes: list[str]) -> str | None:
    """``mode`` if it is one of ``modes`` or None."""
    if mode is not None and mode not in modes:
        raise ValueError(f"render_mode must be one of {modes} or None, got {mode!r}")
    return mode
