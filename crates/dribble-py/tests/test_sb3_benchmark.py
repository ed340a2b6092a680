"""benchmarks/sb3_dribble.py: its greedy test plays the configurations as `dribble eval`
does (checked with a Sarsa policy, without SB3), and a tiny PPO and DQN run writes its JSON
line (only where stable-baselines3 is installed: it is not a dependency of the package)."""

from __future__ import annotations

import importlib.util
import json
import pathlib
import pickle
import shutil
import subprocess
import sys

import pytest

SCRIPT = pathlib.Path(__file__).resolve().parents[1] / "benchmarks" / "sb3_dribble.py"


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=600)


def test_the_greedy_test_equals_dribble_eval(trained):
    out = run("--check-weights", str(trained), "--test-count", "300")
    assert out.returncode == 0, out.stderr
    lines = [json.loads(line) for line in out.stdout.splitlines()]
    assert [line["set"] for line in lines] == ["test", "heldout"]
    for line in lines:
        ours, ref = line["this_script"], line["dribble_eval"]
        assert ours["outcomes"] == ref["outcomes"]
        assert sum(ours["outcomes"].values()) == 300
        for key in ("win_pct", "timeout_pct"):
            assert ours[key] == pytest.approx(ref[key], abs=1e-9)


def test_bad_arguments_are_refused(tmp_path):
    out = run("--episodes", "0")
    assert out.returncode == 2 and "--episodes" in out.stderr
    for args, message in [
        (("--algo", "dqn", "--resume"), "--resume needs --checkpoint"),
        (("--algo", "dqn", "--checkpoint", str(tmp_path), "--resume"), "no checkpoint in"),
        (("--algo", "dqn", "--checkpoint-every", "7"), "multiple of 5"),
        (("--algo", "dqn", "--set", "learning_start=10"), "key one of"),
        (("--algo", "dqn", "--set", "learning_starts"), "key=value"),
    ]:
        out = run(*args)
        assert out.returncode == 2 and message in out.stderr, (args, out.stderr)


@pytest.mark.skipif(
    importlib.util.find_spec("stable_baselines3") is None or importlib.util.find_spec("torch") is None,
    reason="stable-baselines3 and torch are not installed (benchmark-only dependencies)",
)
@pytest.mark.parametrize("algo", ["ppo", "dqn"])
def test_a_tiny_run_writes_its_json_line(algo, tmp_path):
    out_file = tmp_path / "sb3.jsonl"
    out = run("--algo", algo, "--seed", "3", "--episodes", "20", "--test-count", "10", "--out", str(out_file))
    assert out.returncode == 0, out.stderr
    line = json.loads(out_file.read_text().strip())
    assert line == json.loads(out.stdout.strip().splitlines()[-1])
    assert (line["algo"], line["seed"], line["episodes"]) == (algo, 3, 20)
    assert line["env_steps"] >= 20 and line["settings"]["gamma"] == 1.0
    for key in ("test", "heldout"):
        assert sum(line[key]["outcomes"].values()) == 10
        assert 0.0 <= line[f"{key}_win_pct"] <= 100.0 and 0.0 <= line[f"{key}_timeout_pct"] <= 100.0
    assert line["wall_s"] >= line["train_wall_s"] >= 0 and line["cpu_s"] >= line["train_cpu_s"] >= 0


@pytest.mark.skipif(
    importlib.util.find_spec("stable_baselines3") is None or importlib.util.find_spec("torch") is None,
    reason="stable-baselines3 and torch are not installed (benchmark-only dependencies)",
)
@pytest.mark.parametrize("algo", ["dqn", "ppo"])
def test_a_run_stopped_at_checkpoints_and_resumed_is_the_same_run(algo, tmp_path):
    """Stopped at every checkpoint (--max-train-s 0) and resumed until done, a run gives the
    line of the run that never stopped: the same steps, training wins and test outcomes
    (PPO: with rollouts short enough that most checkpoints fall inside an episode)."""
    small = {"dqn": ("--set", "learning_starts=100", "--set", "target_update_interval=50"),
             "ppo": ("--set", "n_steps=64", "--set", "batch_size=32")}[algo]
    common = ("--algo", algo, "--seed", "3", "--episodes", "150", "--test-count", "20", *small)
    whole = run(*common)
    assert whole.returncode == 0, whole.stderr
    ckpt = str(tmp_path / "ckpt")
    out = run(*common, "--checkpoint", ckpt, "--checkpoint-every", "20", "--max-train-s", "0")
    assert out.returncode == 3 and "--resume" in out.stderr, out.stderr
    again = run(*common, "--checkpoint", ckpt)
    assert again.returncode == 2 and "already holds a checkpoint" in again.stderr
    other = run(*common[:3], "4", *common[4:], "--checkpoint", ckpt, "--resume")
    assert other.returncode == 2 and "seed (3, not 4)" in other.stderr, other.stderr
    replayed = 0
    for _ in range(40):
        if algo == "ppo":
            replayed += check_the_replay_is_verified(pathlib.Path(ckpt), common)
        out = run(*common, "--checkpoint", ckpt, "--checkpoint-every", "20", "--max-train-s", "0", "--resume")
        if out.returncode != 3:
            break
    assert out.returncode == 0, out.stderr
    assert algo == "dqn" or replayed > 0, "no PPO checkpoint fell inside an episode"
    a, b = (json.loads(o.stdout.strip().splitlines()[-1]) for o in (whole, out))
    assert b["segments"] > 2 and a["segments"] == 1
    for key in ("episodes", "env_steps", "train_win_pct", "test", "heldout"):
        assert a[key] == b[key], key
    done = run(*common, "--checkpoint", ckpt, "--resume")
    assert done.returncode == 2 and "is finished" in done.stderr


def check_the_replay_is_verified(folder: pathlib.Path, common: tuple[str, ...]) -> int:
    """If the PPO checkpoint in ``folder`` fell inside an episode (1 is returned, else 0), a
    copy with its last action changed is refused on resume: the replay is checked."""
    gen = next(folder.glob("gen-*"))
    with open(gen / "episode.pkl", "rb") as f:
        running = pickle.load(f)
    if not running["actions"]:
        return 0
    bad = folder.parent / "tampered"
    shutil.rmtree(bad, ignore_errors=True)
    shutil.copytree(folder, bad)
    running["actions"][-1] = (running["actions"][-1] + 1) % 5
    with open(bad / gen.name / "episode.pkl", "wb") as f:
        pickle.dump(running, f)
    out = run(*common, "--checkpoint", str(bad), "--checkpoint-every", "20", "--resume")
    assert out.returncode == 1 and "the replay of" in out.stderr, out.stderr
    return 1


def test_a_corrupt_checkpoint_state_is_refused_by_name(tmp_path):
    gen = tmp_path / "gen-5"
    gen.mkdir()
    for text, message in [("{not json", "cannot read"), ('{"algo": "dqn"}', "lacks seed")]:
        (gen / "state.json").write_text(text, encoding="utf-8")
        out = run("--algo", "dqn", "--checkpoint", str(tmp_path), "--resume")
        assert out.returncode == 2 and message in out.stderr and "state.json" in out.stderr, out.stderr
