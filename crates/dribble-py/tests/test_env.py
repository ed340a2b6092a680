"""DribbleEnv: Gymnasium's checker, registration, seeding, test configurations, the task
options, rendering."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import dribble

ID = "dribble/Dribble-v0"


def play(env, actions, seed=None, episodes=3):
    """Observations, rewards and infos of `episodes` episodes with a cyclic action list."""
    out = []
    obs, info = env.reset(seed=seed)
    out.append((obs.tolist(), info))
    k = 0
    for _ in range(episodes):
        while True:
            obs, r, term, trunc, info = env.step(actions[k % len(actions)])
            k += 1
            out.append((obs.tolist(), r, term, trunc, info))
            if term or trunc:
                break
        obs, info = env.reset()
        out.append((obs.tolist(), info))
    return out


@pytest.mark.parametrize("render_mode", [None, "rgb_array", "ansi"])
def test_check_env_passes(render_mode):
    env = gym.make(ID, render_mode=render_mode, disable_env_checker=True).unwrapped
    assert isinstance(env, dribble.DribbleEnv)
    check_env(env, skip_render_check=render_mode is None)


def test_make_runs_an_episode_with_the_studys_spaces():
    env = gym.make(ID)
    assert env.action_space == gym.spaces.Discrete(5)
    space = env.observation_space
    assert space.shape == (5,) and space.dtype == np.float64
    assert list(space.low) == [-1, 0, 0, 0, 0] and list(space.high[:4]) == [1, 360, 360, 360]
    assert dribble.ACTIONS == [
        "HoldBall",
        "Dribble(30,5)",
        "Dribble(330,5)",
        "Dribble(0,5)",
        "Dribble(0,10)",
    ]
    obs, info = env.reset(seed=3)
    assert space.contains(obs) and info["restored"] and info["episode_index"] == 0
    cycles = 0
    while True:
        obs, r, term, trunc, info = env.step(4)
        assert space.contains(obs)
        assert info["duration"] >= 1
        cycles += info["duration"]
        assert info["episode_cycles"] == cycles
        if term or trunc:
            break
        assert r == 0 and info["outcome"] is None
    assert info["outcome"] in dribble.OUTCOMES
    assert r == (1.0 if info["outcome"] == "win" else -1.0)
    assert sum(info["action_counts"]) == info["decision_points"]
    assert info["action_counts"][4] == info["decision_points"]


def test_same_seed_same_trajectories_and_none_continues_the_run():
    actions = [0, 4, 1, 3, 2, 4, 4]
    a = play(dribble.DribbleEnv(), actions, seed=11)
    b = play(dribble.DribbleEnv(), actions, seed=11)
    assert a == b
    c = play(dribble.DribbleEnv(), actions, seed=12)
    assert a[0] != c[0]
    # reset() without a seed continues the run: episode indices 0, 1, 2, ...
    env = dribble.DribbleEnv()
    idx = [info["episode_index"] for *_, info in play(env, actions, seed=11) if "restored" in info]
    assert idx == [0, 1, 2, 3]
    # reset(seed=s) again restarts the run at its episode 0, with the same start.
    first, info = env.reset(seed=11)
    assert info["episode_index"] == 0 and first.tolist() == a[0][0]
    # A fresh environment without a seed draws one from np_random, and reseeding it
    # with the same Gymnasium seed twice gives the same start.
    e1, e2 = dribble.DribbleEnv(), dribble.DribbleEnv()
    e1.reset()
    e2.reset()
    assert e1.reset(seed=5)[0].tolist() == e2.reset(seed=5)[0].tolist()


def test_stamina_schedule_of_run_episodes():
    env = dribble.DribbleEnv()
    restored = []
    stamina = []
    obs, info = env.reset(seed=4)
    for _ in range(11):
        restored.append(info["restored"])
        stamina.append(info["dribbler_stamina"])
        while True:
            *_, term, trunc, _ = env.step(4)
            if term or trunc:
                break
        obs, info = env.reset()
    assert restored == [k % 5 == 0 for k in range(11)]
    assert all(stamina[k] == 8000.0 for k in range(0, 11, 5))
    assert min(stamina) < 8000.0  # carried over between restores


def test_config_index_starts_the_fixed_test_configurations():
    env = dribble.DribbleEnv()
    configs = env.test_configs
    assert len(configs) == 10_000
    for i in [0, 1, 4, 5, 9999, -1 + 10_000]:
        obs, info = env.reset(options={"config_index": i})
        assert info["config_index"] == i and info["episode_index"] is None
        assert info["noise_seed"] == configs[i]["noise_seed"]
        assert info["tie_break_seed"] == dribble.tie_break_seed(configs[i]["noise_seed"])
        assert info["restored"] == (i % 5 == 0)
    # The same configuration after the same predecessors plays the same episode.
    def episode(i):
        env = dribble.DribbleEnv()
        for j in range(i - i % 5, i + 1):
            obs, info = env.reset(options={"config_index": j})
            trace = [obs.tolist()]
            while True:
                obs, r, term, trunc, info = env.step(j % 5)
                trace.append(obs.tolist())
                if term or trunc:
                    break
        return trace, info["outcome"]

    assert episode(7) == episode(7)
    with pytest.raises(ValueError, match="config_index 10000 is outside"):
        env.reset(options={"config_index": 10_000})
    with pytest.raises(ValueError, match="config_index"):
        env.reset(options={"config_index": 1.5})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"config": 1})


def test_another_test_set(tmp_path):
    mine = dribble.StartConfigs.generate(123, 20)
    path = tmp_path / "set.csv"
    mine.to_csv(path)
    assert len(dribble.StartConfigs.from_csv(path)) == 20
    for source in (mine, path, str(path)):
        env = dribble.DribbleEnv(test_configs=source)
        obs, info = env.reset(options={"config_index": 19})
        assert info["noise_seed"] == mine[19]["noise_seed"]
    env = dribble.DribbleEnv()
    env.reset(options={"config_index": 3, "test_configs": mine})
    assert len(env.test_configs) == 20
    bad = tmp_path / "bad.csv"
    bad.write_text("index,adv_x,adv_y,adv_body_deg,drib_x,drib_y,noise_seed\n0,NaN,1,0,-8,0,5\n")
    with pytest.raises(ValueError, match="not finite"):
        dribble.DribbleEnv(test_configs=bad)


def test_task_options_from_a_dict_a_file_and_keywords(tmp_path):
    env = dribble.DribbleEnv({"max_cycles": 30, "skills": {"holder_rule": True}})
    assert env.task["max_cycles"] == 30 and env.task["skills"]["holder_rule"] is True
    env.reset(seed=1)
    while True:
        *_, term, trunc, info = env.step(0)
        if term or trunc:
            break
    assert info["episode_cycles"] <= 30
    run_config = tmp_path / "config.toml"
    run_config.write_text('episodes = 10\nvariant = "1d"\n[task]\nmax_cycles = 77\ntimeout_mode = "Truncate"\n')
    env = dribble.DribbleEnv(run_config, max_cycles=40)
    assert env.task["max_cycles"] == 40 and env.task["timeout_mode"] == "Truncate"
    task_only = tmp_path / "task.toml"
    task_only.write_text("stamina_restore_period = 1\n[skills]\nintercept_max_cycles = 20\n")
    t = dribble.DribbleEnv(task_only, skills={"holder_rule": True}).task
    assert t["stamina_restore_period"] == 1
    assert t["skills"]["intercept_max_cycles"] == 20 and t["skills"]["holder_rule"]
    # Truncation: the cycle limit ends with truncated and reward 0.
    env = dribble.DribbleEnv(max_cycles=5, timeout_mode="Truncate")
    env.reset(seed=2)
    while True:
        _, r, term, trunc, info = env.step(0)
        if term or trunc:
            break
    assert (r, term, trunc, info["outcome"]) == (0.0, False, True, "timeout")


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"max_cycle": 5}, "`max_cycle`: unknown field"),
        ({"skills": {"holder": True}}, "`skills.holder`: unknown field"),
        ({"max_cycles": "many"}, "`max_cycles`: invalid type"),
        ({"max_cycles": 0}, "`max_cycles` must be at least 1"),
        ({"max_cycles": -3}, "`max_cycles`"),
        ({"adversary_min_distance_m": float("nan")}, "adversary_min_distance_m"),
        ({"observation_noise": "Noisy"}, "`observation_noise`: unknown variant"),
        ({"max_cycles": None}, "`max_cycles`: None"),
        ({"max_cycles": 2**70}, "`max_cycles`"),
        ({"server": {"ball_decay": 2.0}}, "ball_decay"),
    ],
)
def test_bad_task_options_name_the_key(kwargs, match):
    with pytest.raises(ValueError, match=match):
        dribble.DribbleEnv(**kwargs)


def test_bad_files_and_modes(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("max_cycles = = 3\n")
    with pytest.raises(ValueError, match="line 1"):
        dribble.DribbleEnv(bad)
    with pytest.raises(ValueError, match="cannot read"):
        dribble.DribbleEnv(tmp_path / "missing.toml")
    with pytest.raises(ValueError, match="render_mode"):
        dribble.DribbleEnv(render_mode="human")
    with pytest.raises(TypeError, match="config must be"):
        dribble.DribbleEnv(config=3)


def test_misuse_raises_gymnasiums_errors():
    env = dribble.DribbleEnv()
    with pytest.raises(gym.error.ResetNeeded):
        env.step(0)
    env.reset(seed=0)
    for bad in [5, -1, 2.5, "a", None, [1]]:
        with pytest.raises(ValueError, match="action"):
            env.step(bad)
    env.step(np.int64(4))  # numpy integers are actions
    while True:
        *_, term, trunc, _ = env.step(4)
        if term or trunc:
            break
    with pytest.raises(gym.error.ResetNeeded, match="episode has ended"):
        env.step(0)
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=-1)
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=2**64)


def test_rendering():
    env = dribble.DribbleEnv(render_mode="rgb_array")
    env.reset(seed=3)
    first = env.render()
    assert first.shape == (440, 480, 3) and first.dtype == np.uint8
    for _ in range(3):
        _, _, term, trunc, _ = env.step(4)
        if term or trunc:
            break
    later = env.render()
    assert not np.array_equal(first, later)
    colours = {tuple(p) for p in later.reshape(-1, 3)}
    assert (40, 80, 255) in colours and (255, 60, 60) in colours  # both players
    assert (58, 141, 58) in colours and (255, 235, 59) in colours  # the field, the right line
    text = dribble.DribbleEnv(render_mode="ansi")
    text.reset(seed=3)
    picture = text.render()
    assert "D" in picture and "A" in picture and "run episode 0" in picture
    with pytest.warns(UserWarning, match="render_mode"):
        assert dribble.DribbleEnv().render() is None
