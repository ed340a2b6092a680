"""A short random rollout of dribble.DribbleVectorEnv: 16 environments stepped together in
Rust over 2 threads, next-step autoreset, outcomes counted from the vector info.

    python crates/dribble-py/examples/random_vector.py
"""

from __future__ import annotations

import collections
import time

import gymnasium as gym
import numpy as np

import dribble

envs = gym.make_vec("dribble/Dribble-v0", num_envs=16, vectorization_mode="vector_entry_point", threads=2)
obs, info = envs.reset(seed=0)
rng = np.random.default_rng(0)
outcomes: collections.Counter[str] = collections.Counter()
cycles = 0
steps = 2_000
start = time.perf_counter()
for _ in range(steps):
    obs, reward, terminated, truncated, info = envs.step(rng.integers(0, 5, size=envs.num_envs))
    cycles += int(info["duration"].sum())
    for code in info["outcome"][info["_outcome"]]:
        outcomes[dribble.OUTCOMES[code]] += 1
elapsed = time.perf_counter() - start
episodes = sum(outcomes.values())
print(f"{steps * envs.num_envs} macro-steps ({cycles} simulated cycles) in {elapsed:.2f} s, {episodes} episodes:")
for code in dribble.OUTCOMES:
    print(f"  {code:15s} {outcomes[code]:6d}  {100 * outcomes[code] / max(episodes, 1):5.1f} %")
envs.close()
