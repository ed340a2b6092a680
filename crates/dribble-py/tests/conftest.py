"""Shared fixtures: the repository, the `dribble` CLI and the Rust tile reference (built
with cargo when not given), and a short training run of the CLI."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]


def _target_dir() -> pathlib.Path:
    if os.environ.get("CARGO_TARGET_DIR"):
        return pathlib.Path(os.environ["CARGO_TARGET_DIR"])
    out = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps"],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=True,
    )
    return pathlib.Path(json.loads(out.stdout)["target_directory"])


def _binary(env_var: str, cargo_args: list[str], relative: str) -> str:
    given = os.environ.get(env_var)
    if given:
        return given
    subprocess.run(["cargo", "build", "--release", "--locked", *cargo_args], cwd=REPO, check=True)
    return str(_target_dir() / "release" / relative)


@pytest.fixture(scope="session")
def cli() -> str:
    """The `dribble` program (DRIBBLE_CLI, or built with cargo)."""
    return _binary("DRIBBLE_CLI", ["-p", "dribble-cli"], "dribble")


@pytest.fixture(scope="session")
def tile_reference() -> str:
    """The Rust reference of tile indices (DRIBBLE_TILE_REFERENCE, or built with cargo)."""
    return _binary(
        "DRIBBLE_TILE_REFERENCE",
        ["-p", "dribble-py", "--example", "tile_reference"],
        "examples/tile_reference",
    )


@pytest.fixture(scope="session")
def trained(cli: str, tmp_path_factory: pytest.TempPathFactory) -> pathlib.Path:
    """weights.bin of a 3,000-episode `dribble train` run (5-D CMAC, seed 7)."""
    run = tmp_path_factory.mktemp("train") / "run"
    subprocess.run(
        [cli, "train", "--out", str(run), "--episodes", "3000", "--seed", "7"],
        check=True,
        capture_output=True,
    )
    return run / "weights.bin"
