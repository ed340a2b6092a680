"""Stable-Baselines3 DQN or PPO on the dribbling task, as benchmark learners beside the
study's Sarsa: train for a budget of *episodes* (the study's is 50,000), then test the
greedy policy on the task's 10,000 fixed test configurations (those of ``dribble eval``)
and on the held-out set (10,000 configurations drawn from seed 5150, those of ``dribble
eval --config-seed 5150``), and append one JSON line with the settings and results.

    python crates/dribble-py/benchmarks/sb3_dribble.py --algo ppo --seed 1 --episodes 50000 \\
        --out docs/benchmark/sb3.jsonl

Needs stable-baselines3 and torch besides the dribble package (neither is a dependency of
the package; they are imported inside main). Training runs on one environment, so training
episode k is episode k of ``dribble train --seed S`` (the same placement and noise
streams); torch runs on one thread.

``--checkpoint DIR`` saves the run every ``--checkpoint-every`` episodes (the model with
its optimiser, DQN's replay buffer, the random generators' states and the episode count)
and, with ``--max-train-s``, stops at the first checkpoint past that time instead of testing
early (exit status 3); the same command with ``--resume`` continues it. A run stopped and
resumed any number of times is the same, bit for bit, as one that never stopped:

* DQN: a checkpoint is taken where SB3 has just finished a train-frequency round at the end
  of a run episode that is a multiple of 5 (where the task restores stamina), and the
  script completes that round as SB3 would;
* PPO: the run learns one rollout (``n_steps`` steps, then its update) per ``learn`` call,
  which is what one long call does, and a checkpoint is taken between two calls, most often
  in the middle of an episode: it keeps that episode's actions so far, and the resumed run
  replays them on the environment rebuilt at that run episode, reaching the same state
  (the task is deterministic for its seed, episode and actions), checked against the
  observation the checkpoint kept.

``--check-weights weights.bin`` runs the same greedy test with a trained Sarsa policy
(``dribble train``'s weights, ties broken as ``dribble eval`` breaks them) and prints it
beside ``Policy.evaluate`` (``dribble eval`` itself): the two must agree, which shows the
test plays the configurations as the Rust protocol does.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pickle
import platform
import random
import shutil
import sys
import time
from pathlib import Path
from typing import Any, Callable

import gymnasium as gym
import numpy as np

import dribble

#: The held-out set of the project's tables: ``dribble eval --config-seed 5150``.
HELDOUT_SEED = 5150
TEST_COUNT = 10_000
#: The distance's scale: the field's diagonal is about 28.3 m.
DIST_HALF = 14.15


class ScaledObservation(gym.ObservationWrapper):
    """The observation ``[pos_y, ang_dribbler, ang_dribbler_adversary, ang_ball_adversary,
    dist_ball_adversary]`` for a network: pos_y as it is (-1, 0, 1), each angle as its cosine
    and sine (continuous across 0/360 degrees), the distance as ``d / 14.15 - 1`` clipped to
    [-1, 2] (-1 at 0 m, 1 at the field's diagonal). Eight values in [-1, 2]."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        low = np.array([-1.0] * 7 + [-1.0], dtype=np.float32)
        high = np.array([1.0] * 7 + [2.0], dtype=np.float32)
        self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)

    def observation(self, obs: np.ndarray) -> np.ndarray:
        return scale(obs)


def scale(obs: np.ndarray) -> np.ndarray:
    a = np.radians(obs[1:4])
    d = min(max(obs[4] / DIST_HALF - 1.0, -1.0), 2.0)
    return np.array(
        [obs[0], *np.cos(a), *np.sin(a), d],
        dtype=np.float32,
    )


def settings_of(algo: str, gamma: float) -> dict[str, Any]:
    """The tuned settings (SB3's defaults where not named)."""
    if algo == "ppo":
        return {
            "policy": "MlpPolicy",
            "net_arch": [64, 64],
            "n_steps": 2048,
            "batch_size": 256,
            "n_epochs": 10,
            "learning_rate": 3e-4,
            "ent_coef": 0.01,
            "gae_lambda": 0.95,
            "clip_range": 0.2,
            "gamma": gamma,
        }
    return {
        "policy": "MlpPolicy",
        "net_arch": [64, 64],
        "buffer_size": 100_000,
        "learning_starts": 5_000,
        "batch_size": 64,
        "learning_rate": 1e-4,
        "train_freq": 4,
        "gradient_steps": 1,
        "target_update_interval": 2_000,
        # Linear from 1 to 0.01 over the first 10 % of the *episode* budget (SB3's own
        # schedule runs over time steps, whose number an episode budget does not fix).
        "exploration_initial_eps": 1.0,
        "exploration_final_eps": 0.01,
        "exploration_fraction_of_episodes": 0.1,
        "gamma": gamma,
    }


def scale_rows(obs: np.ndarray) -> np.ndarray:
    """:func:`scale` of an ``(n, 5)`` array of observations."""
    a = np.radians(obs[:, 1:4])
    d = np.clip(obs[:, 4:5] / DIST_HALF - 1.0, -1.0, 2.0)
    return np.concatenate([obs[:, 0:1], np.cos(a), np.sin(a), d], axis=1).astype(np.float32)


#: Stamina is restored before every 5th test configuration (``stamina_restore_period``), so
#: configurations 5g .. 5g+4 must be played in order by one environment; the groups are
#: independent and are played side by side, one batched policy call per step.
GROUP = 5


def greedy_test(
    make_env: Callable[[], gym.Env],
    act: Callable[[np.ndarray, list[int], list[dict]], np.ndarray],
    count: int,
) -> dict[str, Any]:
    """Configurations 0..count-1 of the test set of ``make_env()``'s environments, one episode
    each, as ``dribble eval`` plays them: group g (configurations 5g..5g+4) in order on one
    environment, which carries the stamina from one to the next. ``act(obs, slots, infos)``
    gets the ``(m, 5)`` observations of the running environments, their group numbers and
    the reset infos of those whose episode just started (else empty dicts), and returns m
    actions. Outcome counts, and rates in %."""
    groups = [list(range(g, min(g + GROUP, count))) for g in range(0, count, GROUP)]
    envs = [make_env() for _ in groups]
    todo = [list(reversed(g)) for g in groups]
    obs = np.zeros((len(groups), 5))
    fresh: list[dict] = [{} for _ in groups]
    outcomes: dict[str, int] = {}
    steps = 0

    def start(slot: int) -> bool:
        if not todo[slot]:
            return False
        obs[slot], fresh[slot] = envs[slot].reset(options={"config_index": todo[slot].pop()})
        return True

    running = [s for s in range(len(groups)) if start(s)]
    while running:
        actions = act(obs[running], running, [fresh[s] for s in running])
        still = []
        for s, a in zip(running, actions):
            fresh[s] = {}
            o, _, terminated, truncated, info = envs[s].step(int(a))
            steps += 1
            obs[s] = o
            if terminated or truncated:
                outcomes[info["outcome"]] = outcomes.get(info["outcome"], 0) + 1
                if start(s):
                    still.append(s)
            else:
                still.append(s)
        running = still
    return {
        "episodes": count,
        "win_pct": 100.0 * outcomes.get("win", 0) / count,
        "timeout_pct": 100.0 * outcomes.get("timeout", 0) / count,
        "outcomes": dict(sorted(outcomes.items())),
        "steps": steps,
    }


def test_sets(config: Any = None) -> list[tuple[str, Callable[[], dribble.DribbleEnv], Any]]:
    """The fixed test configurations and the held-out set: name, environment factory and
    the set (None: the fixed one)."""
    heldout = dribble.StartConfigs.generate(HELDOUT_SEED, TEST_COUNT)
    return [
        ("test", lambda: dribble.DribbleEnv(config=config), None),
        ("heldout", lambda: dribble.DribbleEnv(config=config, test_configs=heldout), heldout),
    ]


def check_weights(path: str, count: int) -> None:
    """The greedy test of this script with a Sarsa policy, beside ``dribble eval``'s."""
    task = dribble.load_policy(path).task
    policies: dict[int, dribble.Policy] = {}  # one per group: each has its own tie-break stream

    def act(obs: np.ndarray, slots: list[int], infos: list[dict]) -> list[int]:
        out = []
        for o, s, info in zip(obs, slots, infos):
            if s not in policies:
                policies[s] = dribble.load_policy(path)
            if "tie_break_seed" in info:  # the episode's first step: seeded as dribble eval
                policies[s].seed(info["tie_break_seed"])
            out.append(policies[s](o))
        return out

    ref_policy = dribble.load_policy(path)
    for name, make_env, configs in test_sets(task):
        policies.clear()
        ours = greedy_test(make_env, act, count)
        ref = ref_policy.evaluate(configs, count)
        print(
            json.dumps(
                {
                    "set": name,
                    "this_script": {k: ours[k] for k in ("win_pct", "timeout_pct", "outcomes")},
                    "dribble_eval": {
                        "win_pct": 100.0 * ref["win_rate"],
                        "timeout_pct": 100.0 * ref["timeout_rate"],
                        "outcomes": {k: v for k, v in ref["outcomes"].items() if v},
                    },
                }
            )
        )
        if ours["outcomes"] != {k: v for k, v in ref["outcomes"].items() if v}:
            sys.exit(f"{name}: the script's test differs from dribble eval")


#: Exit status of a run stopped at a checkpoint by ``--max-train-s`` (resume it with ``--resume``).
EXIT_SUSPENDED = 3
#: The keys a checkpoint must share with the command that resumes it.
RUN_KEYS = ("algo", "seed", "episode_budget", "gamma", "settings")


def parse_set(items: list[str], settings: dict[str, Any]) -> dict[str, Any]:
    """``settings`` with each ``key=value`` of ``--set`` applied (the value as JSON, else a
    string); an unknown key is refused."""
    out = dict(settings)
    for item in items:
        key, eq, text = item.partition("=")
        if not eq or key not in settings or key == "policy":
            raise ValueError(f"--set {item!r}: expected key=value with key one of "
                             f"{sorted(k for k in settings if k != 'policy')}")
        try:
            out[key] = json.loads(text)
        except json.JSONDecodeError:
            out[key] = text
    return out


def latest_checkpoint(folder: Path) -> Path | None:
    """The newest complete checkpoint in ``folder`` (``gen-N`` with the largest N), if any."""
    gens = [(int(p.name[4:]), p) for p in folder.glob("gen-*") if p.name[4:].isdigit()]
    return max(gens)[1] if gens else None


def write_state(gen: Path, state: dict[str, Any]) -> None:
    """Writes ``state.json`` of checkpoint folder ``gen`` whole (a temporary file, renamed)."""
    tmp = gen / "state.json.tmp"
    tmp.write_text(json.dumps(state, indent=1) + "\n", encoding="utf-8")
    os.replace(tmp, gen / "state.json")


def save_checkpoint(folder: Path, model: Any, state: dict[str, Any], extra: dict[str, Any] | None = None) -> Path:
    """Writes generation ``state["episodes"]`` of the run into ``folder``: into a temporary
    folder first, renamed when complete, then the older generations are removed (a crash
    leaves the previous generation whole). ``extra`` (PPO: the running episode) goes to
    ``episode.pkl``."""
    import torch

    folder.mkdir(parents=True, exist_ok=True)
    gen = folder / f"gen-{state['episodes']}"
    tmp = folder / f"tmp-{state['episodes']}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    model.save(tmp / "model.zip", exclude=["exploration_schedule"])
    if hasattr(model, "replay_buffer"):
        model.save_replay_buffer(tmp / "replay.pkl")
    rngs = {
        "numpy": np.random.get_state(),
        "torch": torch.get_rng_state(),
        "python": random.getstate(),
        "action_space": model.action_space.np_random.bit_generator.state,
    }
    with open(tmp / "rng.pkl", "wb") as f:
        pickle.dump(rngs, f)
    if extra is not None:
        with open(tmp / "episode.pkl", "wb") as f:
            pickle.dump(extra, f)
    write_state(tmp, state)
    if gen.exists():
        shutil.rmtree(gen)
    os.replace(tmp, gen)
    for old in folder.glob("gen-*"):
        if old != gen:
            shutil.rmtree(old, ignore_errors=True)
    return gen


def finish_dqn_round(model: Any, step: dict[str, Any]) -> None:
    """What SB3's DQN does after its callback's last step of a train-frequency round, when
    the callback stopped it there instead: store the transition, count the step (target
    network, exploration), count the finished episodes, then train as ``learn`` does after
    a round (stable-baselines3 2.x, off_policy_algorithm.py)."""
    infos, dones = step["infos"], step["dones"]
    model._update_info_buffer(infos, dones)
    model._store_transition(model.replay_buffer, step["buffer_actions"], step["new_obs"], step["rewards"], dones, infos)
    model._update_current_progress_remaining(model.num_timesteps, model._total_timesteps)
    model._on_step()
    model._episode_num += int(np.sum(dones))
    if model.num_timesteps > 0 and model.num_timesteps > model.learning_starts and model.gradient_steps > 0:
        model.train(batch_size=model.batch_size, gradient_steps=model.gradient_steps)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--algo", choices=["dqn", "ppo"], default="ppo")
    p.add_argument("--seed", type=int, default=1, help="run seed (training episodes as dribble train --seed)")
    p.add_argument("--episodes", type=int, default=50_000, help="training budget in finished episodes")
    p.add_argument("--gamma", type=float, default=1.0, help="discount per macro-step (1, the study's)")
    p.add_argument("--test-count", type=int, default=TEST_COUNT, help="configurations of each test set")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override one of the tuned settings (repeatable; the value is read as JSON), e.g. "
        "--set learning_starts=1000; the JSON line records the settings used",
    )
    p.add_argument(
        "--max-train-s",
        type=float,
        help="stop training after this many wall seconds even if the budget is not reached "
        "(the JSON line then says complete: false and how many episodes were trained); with "
        "--checkpoint, stop at the next checkpoint instead, without testing (exit status 3)",
    )
    p.add_argument("--checkpoint", metavar="DIR", help="keep a checkpoint of the run in DIR (see above)")
    p.add_argument(
        "--checkpoint-every",
        type=int,
        default=10_000,
        metavar="EPISODES",
        help="episodes between checkpoints (a multiple of 5; default 10000)",
    )
    p.add_argument("--resume", action="store_true", help="continue the run checkpointed in --checkpoint")
    p.add_argument("--out", help="append the JSON line to this file (it is always printed)")
    p.add_argument("--check-weights", metavar="WEIGHTS", help="test a dribble weights file instead (see above)")
    args = p.parse_args(argv)
    if args.episodes < 1 or not 1 <= args.test_count <= TEST_COUNT or not 0.0 < args.gamma <= 1.0:
        p.error("--episodes >= 1, --test-count in [1, 10000] and --gamma in (0, 1] please")
    if args.checkpoint_every < 5 or args.checkpoint_every % GROUP:
        p.error("--checkpoint-every must be a positive multiple of 5")
    if args.resume and not args.checkpoint:
        p.error("--resume needs --checkpoint DIR")
    try:
        settings = parse_set(args.set, settings_of(args.algo, args.gamma))
    except ValueError as e:
        p.error(str(e))
    if args.check_weights:
        check_weights(args.check_weights, args.test_count)
        return 0
    folder = Path(args.checkpoint) if args.checkpoint else None
    run_id = {"algo": args.algo, "seed": args.seed, "episode_budget": args.episodes, "gamma": args.gamma,
              "settings": settings}
    saved: dict[str, Any] | None = None
    gen: Path | None = None  # the newest checkpoint: the one resumed, then each one written
    if folder is not None:
        gen = latest_checkpoint(folder)
        if gen is not None and not args.resume:
            p.error(f"{folder} already holds a checkpoint ({gen.name}): add --resume to continue it, "
                    "or give another --checkpoint")
        if args.resume:
            if gen is None:
                p.error(f"--resume: no checkpoint in {folder}")
            try:
                saved = json.loads((gen / "state.json").read_text(encoding="utf-8"))
                missing = [k for k in (*RUN_KEYS, "episodes", "wins", "train_wall_s", "train_cpu_s", "segments")
                           if k not in saved]
            except (OSError, ValueError, TypeError) as e:
                p.error(f"--resume: cannot read {gen / 'state.json'}: {e}")
            if missing:
                p.error(f"--resume: {gen / 'state.json'} lacks {', '.join(missing)}")
            differ = [k for k in RUN_KEYS if saved[k] != run_id[k]]
            if differ:
                p.error(f"--resume: the checkpoint in {folder} has other "
                        + ", ".join(f"{k} ({saved[k]!r}, not {run_id[k]!r})" for k in differ))
            if saved.get("finished"):
                p.error(f"--resume: the run in {folder} is finished (its JSON line was written)")

    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.callbacks import BaseCallback

    torch.set_num_threads(1)
    print(f"{args.algo} settings: {json.dumps(settings)}", file=sys.stderr)

    class EpisodeBudget(BaseCallback):
        """Counts finished training episodes (and wins); stops at the budget, and (with a
        checkpoint folder) DQN at the checkpoints, with the step's data for
        :func:`finish_dqn_round`, while for PPO it keeps the running episode's actions."""

        def __init__(self, budget: int, max_s: float | None, every: int | None, dqn: bool) -> None:
            super().__init__()
            self.dqn = dqn
            # PPO with checkpoints: the actions of the running episode (the replay of a resume).
            self.episode_actions: list[int] = []
            self.budget, self.episodes, self.wins = budget, 0, 0
            self.next_report = time.monotonic() + 60
            self.deadline = None if max_s is None else time.monotonic() + max_s
            self.out_of_time = False
            self.every = every
            self.next_checkpoint = every
            self.paused: dict[str, Any] | None = None

        def _on_step(self) -> bool:
            ended = False
            for done, info in zip(self.locals["dones"], self.locals["infos"]):
                if done:
                    self.episodes += 1
                    self.wins += info.get("outcome") == "win"
                    ended = True
            if self.every is not None and not self.dqn:
                if ended:
                    self.episode_actions.clear()
                else:
                    self.episode_actions.append(int(self.locals["actions"][0]))
            if time.monotonic() > self.next_report:
                self.next_report += 60
                print(
                    f"  {self.episodes} episodes, {self.num_timesteps} steps, "
                    f"training wins {100.0 * self.wins / max(self.episodes, 1):.1f} %",
                    file=sys.stderr,
                )
            if self.deadline is not None and time.monotonic() > self.deadline:
                self.out_of_time = True
                if self.every is None:
                    return False
            if self.episodes >= self.budget:
                return False
            if (
                self.every is not None
                and self.dqn
                and ended
                and self.episodes % GROUP == 0
                and (self.episodes >= self.next_checkpoint or self.out_of_time)
                and self.locals["num_collected_steps"] == self.model.train_freq.frequency
            ):
                self.paused = {k: self.locals[k] for k in ("buffer_actions", "new_obs", "rewards", "dones", "infos")}
                return False
            return True

    env = ScaledObservation(gym.make("dribble/Dribble-v0"))
    env.reset(seed=args.seed)  # run seed: episode k starts as dribble train --seed's
    counter = EpisodeBudget(args.episodes, args.max_train_s, args.checkpoint_every if folder else None,
                            args.algo == "dqn")
    common = {"gamma": args.gamma, "seed": args.seed, "device": "cpu", "verbose": 0}
    net = {"net_arch": settings["net_arch"]}
    if saved is not None:
        assert gen is not None
        try:
            if args.algo == "dqn":
                model = sb3.DQN.load(gen / "model.zip", env=env, device="cpu")
                model.load_replay_buffer(gen / "replay.pkl")
                running: dict[str, Any] = {"actions": [], "episode_start": True}
            else:
                model = sb3.PPO.load(gen / "model.zip", env=env, device="cpu")
                with open(gen / "episode.pkl", "rb") as f:
                    running = pickle.load(f)
            with open(gen / "rng.pkl", "rb") as f:
                rngs = pickle.load(f)
        except (OSError, ValueError, KeyError, EOFError, pickle.UnpicklingError) as e:
            sys.exit(f"--resume: cannot read the checkpoint {gen}: {e}")
        np.random.set_state(rngs["numpy"])
        torch.set_rng_state(rngs["torch"])
        random.setstate(rngs["python"])
        model.action_space.np_random.bit_generator.state = rngs["action_space"]
        # The environment at run episode `episodes` as SB3 had it (DQN: at its start, a
        # multiple of 5, stamina restored; PPO: after the running episode's actions so far):
        # its observation is the one the next step acts on.
        raw = model.get_env().envs[0]
        obs, _ = raw.reset(seed=args.seed)
        for _ in range(saved["episodes"]):
            obs, _ = raw.reset()
        for a in running["actions"]:
            obs, _, terminated, truncated, _ = raw.step(a)
            if terminated or truncated:
                sys.exit(f"--resume: the replay of {gen}'s running episode ended early")
        model._last_obs = np.asarray(obs, dtype=np.float32)[None]
        if "last_obs" in running and not np.array_equal(model._last_obs, running["last_obs"]):
            sys.exit(f"--resume: the replay of {gen}'s running episode does not reach its observation")
        if args.algo == "dqn":
            model._last_original_obs = model._last_obs
        model._last_episode_starts = np.array([running["episode_start"]], dtype=bool)
        counter.episode_actions = list(running["actions"])
        counter.episodes, counter.wins = saved["episodes"], saved["wins"]
        counter.next_checkpoint = saved["episodes"] + args.checkpoint_every
        print(f"resuming {folder} at episode {saved['episodes']} ({gen.name})", file=sys.stderr)
    elif args.algo == "ppo":
        model = sb3.PPO(
            "MlpPolicy",
            env,
            n_steps=settings["n_steps"],
            batch_size=settings["batch_size"],
            n_epochs=settings["n_epochs"],
            learning_rate=settings["learning_rate"],
            ent_coef=settings["ent_coef"],
            gae_lambda=settings["gae_lambda"],
            clip_range=settings["clip_range"],
            policy_kwargs=net,
            **common,
        )
    else:
        model = sb3.DQN(
            "MlpPolicy",
            env,
            buffer_size=settings["buffer_size"],
            learning_starts=settings["learning_starts"],
            batch_size=settings["batch_size"],
            learning_rate=settings["learning_rate"],
            train_freq=settings["train_freq"],
            gradient_steps=settings["gradient_steps"],
            target_update_interval=settings["target_update_interval"],
            exploration_initial_eps=settings["exploration_initial_eps"],
            exploration_final_eps=settings["exploration_final_eps"],
            policy_kwargs=net,
            **common,
        )
    if args.algo == "dqn":
        e0, e1 = settings["exploration_initial_eps"], settings["exploration_final_eps"]
        span = max(1.0, settings["exploration_fraction_of_episodes"] * args.episodes)
        model.exploration_schedule = lambda _progress: e0 + (e1 - e0) * min(1.0, counter.episodes / span)

    # SB3 learns until a number of steps; the callback ends the run at the episode budget
    # first (an episode is at most 600 cycles, so at most 600 macro-steps), or pauses it at
    # a checkpoint.
    prior_wall = saved["train_wall_s"] if saved else 0.0
    prior_cpu = saved["train_cpu_s"] if saved else 0.0
    segments = saved["segments"] + 1 if saved else 1
    wall0, cpu0 = time.perf_counter(), time.process_time()
    fresh = saved is None
    state = saved  # of the newest checkpoint, `gen`
    # With checkpoints PPO learns one rollout and its update per call (SB3 adds the steps
    # done to a call's total when `reset_num_timesteps` is false), as one long call would.
    steps_per_call = settings["n_steps"] if folder is not None and args.algo == "ppo" else 600 * args.episodes
    while True:
        model.learn(total_timesteps=steps_per_call, callback=counter, reset_num_timesteps=fresh)
        fresh = False
        extra = None
        if args.algo == "dqn":
            if counter.paused is None:
                break
            finish_dqn_round(model, counter.paused)
            counter.paused = None
        else:
            if folder is None or counter.episodes >= args.episodes:
                break
            if counter.episodes < counter.next_checkpoint and not counter.out_of_time:
                continue
            extra = {
                "actions": list(counter.episode_actions),
                "episode_start": bool(model._last_episode_starts[0]),
                "last_obs": np.array(model._last_obs),
            }
        counter.next_checkpoint = counter.episodes + args.checkpoint_every
        state = {
            **run_id,
            "episodes": counter.episodes,
            "wins": counter.wins,
            "num_timesteps": int(model.num_timesteps),
            "train_wall_s": prior_wall + time.perf_counter() - wall0,
            "train_cpu_s": prior_cpu + time.process_time() - cpu0,
            "segments": segments,
        }
        gen = save_checkpoint(folder, model, state, extra)  # type: ignore[arg-type]
        print(f"  checkpoint {gen} at episode {counter.episodes}", file=sys.stderr)
        if counter.out_of_time:
            print(f"suspended at episode {counter.episodes} of {args.episodes}: run the same command "
                  "with --resume to continue", file=sys.stderr)
            return EXIT_SUSPENDED
    train_wall = prior_wall + time.perf_counter() - wall0
    train_cpu = prior_cpu + time.process_time() - cpu0
    if counter.episodes < args.episodes and not counter.out_of_time:
        sys.exit(f"training stopped after {counter.episodes} of {args.episodes} episodes")

    policy = model.policy
    policy.set_training_mode(False)

    def act(obs: np.ndarray, _slots: list[int], _infos: list[dict]) -> np.ndarray:
        """The greedy action of each row (the first of equal values, as argmax)."""
        with torch.no_grad():
            x = torch.as_tensor(scale_rows(obs))
            if args.algo == "dqn":
                return policy.q_net(x).argmax(dim=1).numpy()
            return policy.get_distribution(x).distribution.probs.argmax(dim=1).numpy()

    (_, make_test, _), (_, make_held, _) = test_sets()
    test = greedy_test(make_test, act, args.test_count)
    held = greedy_test(make_held, act, args.test_count)
    wall, cpu = prior_wall + time.perf_counter() - wall0, prior_cpu + time.process_time() - cpu0
    line = {
        "algo": args.algo,
        "seed": args.seed,
        "settings": settings,
        "observation": "pos_y, cos and sin of the 3 angles, distance/14.15 - 1 clipped to [-1, 2]",
        "episodes": counter.episodes,
        "episode_budget": args.episodes,
        "complete": counter.episodes >= args.episodes,
        "env_steps": int(model.num_timesteps),
        "train_win_pct": round(100.0 * counter.wins / counter.episodes, 2),
        "train_wall_s": round(train_wall, 1),
        "train_cpu_s": round(train_cpu, 1),
        "steps_per_s": round(model.num_timesteps / train_wall, 1),
        "wall_s": round(wall, 1),
        "cpu_s": round(cpu, 1),
        "segments": segments,
        "checkpoint_every": args.checkpoint_every if folder else None,
        "test": {"configs": f"the {args.test_count} first fixed test configurations", **test},
        "heldout": {"configs": f"the {args.test_count} first of seed {HELDOUT_SEED}", **held},
        "test_win_pct": test["win_pct"],
        "test_timeout_pct": test["timeout_pct"],
        "heldout_win_pct": held["win_pct"],
        "heldout_timeout_pct": held["timeout_pct"],
        "versions": {
            "stable_baselines3": sb3.__version__,
            "torch": torch.__version__,
            "dribble": dribble.__version__,
            "python": platform.python_version(),
        },
    }
    text = json.dumps(line)
    print(text)
    if args.out:
        with open(args.out, "a", encoding="utf-8") as f:
            f.write(text + "\n")
    if gen is not None:  # a later --resume is refused
        write_state(gen, {**state, "finished": True})  # type: ignore[dict-item]
    return 0 if math.isfinite(test["win_pct"]) else 1


if __name__ == "__main__":
    sys.exit(main())
