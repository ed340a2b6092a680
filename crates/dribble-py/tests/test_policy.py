"""load_policy: a weights.bin of `dribble train` replays `dribble eval` exactly from
Python, on the first 200 fixed test configurations; bad weights files are refused."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest

import dribble

N = 200


def python_eval(policy, n):
    """`dribble eval` from Python: DribbleEnv on configurations 0..n-1 in order, greedy
    actions with the tie-break stream of each configuration."""
    env = dribble.DribbleEnv(config=policy.task)
    outcomes, cycles, decisions = [], [], []
    for i in range(n):
        obs, info = env.reset(options={"config_index": i})
        policy.seed(info["tie_break_seed"])
        while True:
            obs, r, term, trunc, info = env.step(policy(obs))
            if term or trunc:
                break
        outcomes.append(info["outcome"])
        cycles.append(info["episode_cycles"])
        decisions.append(info["decision_points"])
    return outcomes, cycles, decisions


def test_load_policy_and_env_reproduce_dribble_eval(cli, trained, tmp_path):
    configs = dribble.StartConfigs.test_v1().head(N)
    csv = tmp_path / "first200.csv"
    configs.to_csv(csv)
    out = subprocess.run(
        [cli, "eval", "--weights", str(trained), "--configs-file", str(csv), "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    want = json.loads(out.stdout)
    assert want["episodes"] == N and want["complete"]
    policy = dribble.load_policy(trained)
    assert policy.variant == "5d" and policy.tiles > 0
    outcomes, cycles, decisions = python_eval(policy, N)
    counts = {o: outcomes.count(o) for o in dribble.OUTCOMES}
    assert counts == want["outcomes"]
    assert sum(cycles) / N == want["mean_cycles"]
    assert counts["win"] == want["wins"] and 0 < counts["win"] < N
    assert len({o for o in outcomes}) >= 2
    # Per episode: the same as Rust's own loop (dribble_learn's play_episode, in order).
    rust = policy.episodes(configs)
    assert rust["outcome"] == outcomes
    assert rust["cycles"].tolist() == cycles
    assert rust["decision_points"].tolist() == decisions
    # And `dribble eval` itself through the binding (parallel, in chunks).
    got = policy.evaluate(configs, threads=2)
    for k in ("episodes", "wins", "outcomes", "mean_cycles", "win_rate", "timeout_rate"):
        assert got[k] == want[k], k


def test_tie_breaks_matter_and_are_reproducible(trained):
    policy = dribble.load_policy(trained)
    unseen = np.array([1.0, 123.0, 17.0, 250.0, 27.0])  # a state the training never saw
    assert policy.q_values(unseen).tolist() == [0.0] * 5
    policy.seed(1)
    a = [policy(unseen) for _ in range(30)]
    policy.seed(1)
    assert [policy(unseen) for _ in range(30)] == a
    assert len(set(a)) > 1  # all five tie: the generator chooses


def test_policy_inputs_and_outputs(trained):
    policy = dribble.load_policy(trained)
    env = dribble.DribbleEnv(config=policy.task)
    obs, _ = env.reset(seed=0)
    q = policy.q_values(obs)
    assert q.shape == (5,) and q.dtype == np.float64
    assert policy(obs) in range(5)
    assert policy(obs.tolist()) in range(5)
    for bad, match in [
        ([0, 1, 2, np.nan, 4], "not finite"),
        ([0.5, 1, 2, 3, 4], "pos_y"),
        ([0, 1, 2], r"shape \(5,\)"),
        (["a"] * 5, "real numbers"),
    ]:
        with pytest.raises(ValueError, match=match):
            policy(bad)
        with pytest.raises(ValueError, match=match):
            policy.q_values(bad)


def test_bad_weights_files(trained, tmp_path):
    with pytest.raises(FileNotFoundError):
        dribble.load_policy(tmp_path / "none.bin")
    junk = tmp_path / "junk.bin"
    junk.write_bytes(b"this is not a weights file at all, not even close......")
    with pytest.raises(ValueError, match="magic"):
        dribble.load_policy(junk)
    data = trained.read_bytes()
    cut = tmp_path / "cut.bin"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="truncated|bytes"):
        dribble.load_policy(cut)
    flipped = bytearray(data)
    flipped[len(data) // 2] ^= 0x40
    bad = tmp_path / "flipped.bin"
    bad.write_bytes(bytes(flipped))
    with pytest.raises(ValueError, match="checksum"):
        dribble.load_policy(bad)
    tiles = tmp_path / "tiles.bin"
    dribble.TileCoder([1.0], 2).save(tiles)
    with pytest.raises(ValueError, match="magic"):
        dribble.load_policy(tiles)
