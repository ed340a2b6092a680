"""Linear SMDP Sarsa(0) in pure Python over dribble.TileCoder: the study's learner
(5-D CMAC of 32 tilings, alpha 0.125 shared by the active tiles, epsilon 0.01, gamma 1) on
dribble.DribbleEnv, then a greedy test on the first fixed test configurations.

    python crates/dribble-py/examples/sarsa.py --episodes 20000 --test 1000

Only numpy and the dribble package: the weights are a numpy array with one row per tile
and one column per action, grown as the tile table grows.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import dribble


class LinearSarsa:
    def __init__(self, coder: dribble.TileCoder, alpha: float, epsilon: float, gamma: float, seed: int):
        self.coder = coder
        self.alpha = alpha / coder.num_active
        self.epsilon = epsilon
        self.gamma = gamma
        self.w = np.zeros((4096, 5))
        self.rng = np.random.default_rng(seed)

    def tiles(self, obs: np.ndarray) -> np.ndarray:
        idx = self.coder.indices(obs)
        if self.coder.size > len(self.w):
            grown = np.zeros((2 * self.coder.size, 5))
            grown[: len(self.w)] = self.w
            self.w = grown
        return idx

    def greedy(self, q: np.ndarray) -> int:
        best = np.flatnonzero(q == q.max())
        return int(best[0] if len(best) == 1 else self.rng.choice(best))

    def choose(self, q: np.ndarray) -> int:
        if self.rng.random() < self.epsilon:
            return int(self.rng.integers(5))
        return self.greedy(q)

    def episode(self, env: dribble.DribbleEnv, obs: np.ndarray) -> str:
        idx = self.tiles(obs)
        q = self.w[idx].sum(axis=0)
        a = self.choose(q)
        while True:
            obs, r, terminated, truncated, info = env.step(a)
            if terminated:
                self.w[idx, a] += self.alpha * (r - q[a])
                return info["outcome"]
            nidx = self.tiles(obs)
            nq = self.w[nidx].sum(axis=0)
            na = self.choose(nq)
            # SMDP target: gamma ** (cycles the macro-action lasted).
            target = r + self.gamma ** info["duration"] * nq[na]
            self.w[idx, a] += self.alpha * (target - q[a])
            if truncated:
                return info["outcome"]
            idx, q, a = nidx, nq, na

    def q_values(self, obs: np.ndarray) -> np.ndarray:
        idx = self.coder.indices(obs, readonly=True)
        seen = idx[idx != dribble.UNSEEN]
        return self.w[seen].sum(axis=0)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=20_000)
    p.add_argument("--test", type=int, default=1_000, help="fixed test configurations for the greedy test")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--report", type=int, default=2_000, help="print the training win rate every N episodes")
    a = p.parse_args()

    env = dribble.DribbleEnv()
    learner = LinearSarsa(dribble.TileCoder.study_5d(), alpha=0.125, epsilon=0.01, gamma=1.0, seed=a.seed)
    start = time.perf_counter()
    wins = []
    obs, _ = env.reset(seed=a.seed)
    for k in range(a.episodes):
        if k:
            obs, _ = env.reset()
        wins.append(learner.episode(env, obs) == "win")
        if (k + 1) % a.report == 0:
            print(
                f"episode {k + 1}: training win rate of the last {a.report} {100 * np.mean(wins[-a.report:]):.1f} %,"
                f" {learner.coder.size} tiles, {time.perf_counter() - start:.0f} s"
            )
    # Greedy test on the fixed configurations, in order (dribble eval's stamina schedule).
    test = dribble.DribbleEnv()
    outcomes = []
    for i in range(a.test):
        obs, _ = test.reset(options={"config_index": i})
        while True:
            obs, r, term, trunc, info = test.step(learner.greedy(learner.q_values(obs)))
            if term or trunc:
                outcomes.append(info["outcome"])
                break
    win = 100 * outcomes.count("win") / len(outcomes)
    timeouts = 100 * outcomes.count("timeout") / len(outcomes)
    print(
        f"after {a.episodes} training episodes: greedy test win rate {win:.1f} % on the first {a.test}"
        f" fixed test configurations ({timeouts:.1f} % timeouts), {time.perf_counter() - start:.0f} s in all"
    )


if __name__ == "__main__":
    main()
