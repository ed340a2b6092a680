"""DribbleVectorEnv: N single environments, Gymnasium's own SyncVectorEnv, next-step
autoreset, threads, errors."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import dribble

ID = "dribble/Dribble-v0"


def actions_for(t: int, n: int) -> np.ndarray:
    return np.random.default_rng(1000 + t).integers(0, 5, size=n)


def single_trajectories(n: int, seed: int, steps: int):
    """N DribbleEnvs driven as a next-step-autoreset vector would drive them."""
    envs = [dribble.DribbleEnv() for _ in range(n)]
    obs = [e.reset(seed=seed + i)[0] for i, e in enumerate(envs)]
    done = [False] * n
    out = [np.array(obs)]
    rewards, terms, truncs = [], [], []
    for t in range(steps):
        a = actions_for(t, n)
        row_o, row_r, row_te, row_tr = [], [], [], []
        for i, e in enumerate(envs):
            if done[i]:
                o, _ = e.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, _ = e.step(int(a[i]))
            done[i] = te or tr
            row_o.append(o)
            row_r.append(r)
            row_te.append(te)
            row_tr.append(tr)
        out.append(np.array(row_o))
        rewards.append(row_r)
        terms.append(row_te)
        truncs.append(row_tr)
    return out, np.array(rewards), np.array(terms), np.array(truncs)


def vector_trajectories(venv, seed: int, steps: int):
    obs, _ = venv.reset(seed=seed)
    out = [obs]
    rewards, terms, truncs = [], [], []
    for t in range(steps):
        o, r, te, tr, _ = venv.step(actions_for(t, venv.num_envs))
        out.append(o)
        rewards.append(r)
        terms.append(te)
        truncs.append(tr)
    return out, np.array(rewards), np.array(terms), np.array(truncs)


@pytest.mark.parametrize("threads", [1, 2])
def test_vector_env_equals_n_single_envs(threads):
    n, seed, steps = 6, 100, 120
    want = single_trajectories(n, seed, steps)
    got = vector_trajectories(dribble.DribbleVectorEnv(n, threads=threads), seed, steps)
    assert want[2].any(), "some episodes ended, so autoresets were exercised"
    for w, g in zip(want[0], got[0]):
        np.testing.assert_array_equal(w, g)
    for k in (1, 2, 3):
        np.testing.assert_array_equal(want[k], got[k])


def test_vector_env_equals_gymnasiums_sync_vector_env():
    n, seed, steps = 4, 7, 100
    sync = gym.make_vec(ID, num_envs=n, vectorization_mode="sync")
    assert sync.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    ours = gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point")
    assert isinstance(ours, dribble.DribbleVectorEnv)
    assert ours.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert ours.observation_space == sync.observation_space
    assert ours.action_space == sync.action_space
    assert ours.single_observation_space == sync.single_observation_space
    want = vector_trajectories(sync, seed, steps)
    got = vector_trajectories(ours, seed, steps)
    for w, g in zip(want[0], got[0]):
        np.testing.assert_array_equal(w, g)
        assert ours.observation_space.contains(g)
    for k in (1, 2, 3):
        np.testing.assert_array_equal(want[k], got[k])


def test_make_vec_passes_task_options_and_threads_do_not_change_results():
    v = gym.make_vec(ID, num_envs=3, vectorization_mode="vector_entry_point", max_cycles=50, threads=2)
    assert v.task["max_cycles"] == 50 and v.threads == 2
    a = vector_trajectories(dribble.DribbleVectorEnv(16, threads=1), 3, 40)
    b = vector_trajectories(dribble.DribbleVectorEnv(16, threads=2), 3, 40)
    for x, y in zip(a[0], b[0]):
        np.testing.assert_array_equal(x, y)


def test_next_step_autoreset_and_infos():
    v = dribble.DribbleVectorEnv(2)
    obs, info = v.reset(seed=[5, 9])
    assert list(info["episode_index"]) == [0, 0] and info["restored"].all()
    ended_at = None
    for t in range(200):
        o, r, te, tr, info = v.step(np.array([4, 0]))
        if ended_at is not None:
            assert info["autoreset"][0] and r[0] == 0 and not te[0] and not tr[0]
            assert info["duration"][0] == 0 and info["episode_cycles"][0] == 0
            break
        if te[0] or tr[0]:
            ended_at = t
            assert info["_outcome"][0] and dribble.OUTCOMES[info["outcome"][0]] in dribble.OUTCOMES
            assert r[0] in (-1.0, 1.0)
        else:
            assert info["outcome"][0] == -1 and not info["_outcome"][0]
    assert ended_at is not None
    for k in ("duration", "episode_cycles", "decision_points", "outcome", "autoreset"):
        assert info[k].shape == (2,) and f"_{k}" in info


def test_vector_config_indices():
    v = dribble.DribbleVectorEnv(3)
    obs, info = v.reset(options={"config_index": [0, None, 7]})
    assert list(info["config_index"]) == [0, -1, 7]
    assert list(info["_config_index"]) == [True, False, True]
    configs = dribble.StartConfigs.test_v1()
    assert info["noise_seed"][2] == configs[7]["noise_seed"]
    single = dribble.DribbleEnv()
    o, _ = single.reset(options={"config_index": 7})
    np.testing.assert_array_equal(obs[2], o)
    obs, info = v.reset(options={"config_index": 5})
    assert list(info["config_index"]) == [5, 5, 5] and info["restored"].all()
    with pytest.raises(ValueError, match="config_index 10000"):
        v.reset(options={"config_index": [0, 1, 10_000]})
    with pytest.raises(ValueError, match="config indices"):
        v.reset(options={"config_index": [0, 1]})


def test_vector_misuse():
    v = dribble.DribbleVectorEnv(3)
    with pytest.raises(gym.error.ResetNeeded):
        v.step(np.zeros(3, dtype=np.int64))
    v.reset(seed=1)
    with pytest.raises(ValueError, match="dtype"):
        v.step(np.zeros(3))
    with pytest.raises(ValueError, match="shape"):
        v.step(np.zeros(4, dtype=np.int64))
    with pytest.raises(ValueError, match="environment 1: action 9"):
        v.step(np.array([0, 9, 0]))
    with pytest.raises(ValueError, match="seeds"):
        v.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="num_envs"):
        dribble.DribbleVectorEnv(0)
    with pytest.raises(ValueError, match="`max_cycle`"):
        dribble.DribbleVectorEnv(2, max_cycle=3)
    v.step(np.array([0, 1, 2], dtype=np.int32))  # any integer dtype


def test_vector_rendering():
    v = dribble.DribbleVectorEnv(2, render_mode="rgb_array")
    v.reset(seed=0)
    frames = v.render()
    assert len(frames) == 2 and frames[0].shape == (440, 480, 3)
    t = dribble.DribbleVectorEnv(2, render_mode="ansi")
    t.reset(seed=0)
    assert all("D" in s for s in t.render())
