"""Speed of the dribble package from Python (not a test: a measurement to read).

    python crates/dribble-py/bench/bench.py [--scale 1.0]

Macro-steps per second with random actions of DribbleEnv (the class, and through
gymnasium.make with its wrappers), the same trajectories stepped in Rust alone (the
overhead of the Python step is the difference), DribbleVectorEnv with 1, 8 and 64
environments on 1 and 2 threads, Gymnasium's CartPole-v1 as the yardstick, and the tile
coder per 5-D lookup (one point and batched) against numpy-ml's tiles3 and tile-coder-rs
when they are installed (benchmark-only: `pip install numpy-ml tile-coder-rs`; numpy-ml's
package does not import on Python >= 3.10, so its tiles3.py is loaded from its file).
Medians of --repeat runs, wall time and the process's CPU time (every thread): on a
shared machine the CPU time is the cost, the wall time what was obtained. The last line
is `vector_steps_per_s: X` (64 environments, all cores, wall time).
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import platform
import statistics
import time
from typing import Callable

import gymnasium as gym
import numpy as np

import dribble
from dribble import _dribble


CPU: list[float] = []


def median_time(fn: Callable[[], object], repeat: int) -> float:
    """Median wall seconds of `fn` (a float it returns is its own timing); the median CPU
    seconds of the process (every thread) is appended to CPU."""
    times, cpu = [], []
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        r = fn()
        elapsed = time.perf_counter() - t
        cpu.append(time.process_time() - c)
        times.append(r if isinstance(r, float) else elapsed)
    CPU.append(statistics.median(cpu))
    return statistics.median(times)


def single_env(actions: list[int], seed: int) -> Callable[[], None]:
    env = dribble.DribbleEnv()

    def run() -> None:
        env.reset(seed=seed)
        step = env.step
        for a in actions:
            _, _, term, trunc, _ = step(a)
            if term or trunc:
                env.reset()

    return run


def made_env(env_id: str, actions: list[int], seed: int) -> Callable[[], None]:
    env = gym.make(env_id)

    def run() -> None:
        env.reset(seed=seed)
        for a in actions:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()

    return run


def vector_env(n: int, threads: int, steps: int, seed: int) -> Callable[[], None]:
    v = dribble.DribbleVectorEnv(n, threads=threads)
    acts = np.random.default_rng(seed).integers(0, 5, size=(steps, n))

    def run() -> None:
        v.reset(seed=seed)
        for a in acts:
            v.step(a)

    return run


def random_observations(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x = np.empty((n, 5))
    x[:, 0] = rng.integers(-1, 2, size=n)
    x[:, 1:4] = rng.uniform(0, 360, size=(n, 3))
    x[:, 4] = rng.uniform(0, 28.3, size=n)
    return x


def load_tiles3():
    spec = importlib.util.find_spec("numpy_ml")
    if spec is None or not spec.submodule_search_locations:
        return None
    path = os.path.join(spec.submodule_search_locations[0], "rl_models", "tiles", "tiles3.py")
    s = importlib.util.spec_from_file_location("tiles3", path)
    mod = importlib.util.module_from_spec(s)
    s.loader.exec_module(mod)
    return mod


def main() -> None:
    p = argparse.ArgumentParser(description="speed of the dribble package")
    p.add_argument("--scale", type=float, default=1.0, help="multiplies every workload")
    p.add_argument("--repeat", type=int, default=3)
    a = p.parse_args()
    cores = os.cpu_count() or 1
    print(f"machine: {platform.processor() or platform.machine()}, {cores} cores, Python {platform.python_version()}")
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    rows: list[tuple[str, ...]] = []

    # -- single environment: Python vs the same trajectories in Rust alone
    n = int(50_000 * a.scale)
    actions = np.random.default_rng(1).integers(0, 5, size=n)
    alist = actions.tolist()
    t_py = median_time(single_env(alist, 7), a.repeat)
    t_rust = median_time(lambda: _dribble.bench_rust_steps(7, actions)[2], a.repeat)
    _, episodes, _ = _dribble.bench_rust_steps(7, actions)
    t_make = median_time(made_env("dribble/Dribble-v0", alist, 7), a.repeat)
    c_py, c_rust, c_make = CPU[-3:]
    rows.append(("DribbleEnv.step, random actions (reset after each end)", f"{n / t_py:,.0f} steps/s", f"{1e6 * t_py / n:.2f} µs", f"{1e6 * c_py / n:.2f} µs"))
    rows.append(("the same trajectories in Rust alone", f"{n / t_rust:,.0f} steps/s", f"{1e6 * t_rust / n:.2f} µs", f"{1e6 * c_rust / n:.2f} µs"))
    rows.append(("overhead of the Python step (difference)", "", f"{1e6 * (t_py - t_rust) / n:.2f} µs", f"{1e6 * (c_py - c_rust) / n:.2f} µs"))
    rows.append(("gymnasium.make('dribble/Dribble-v0') (with its wrappers)", f"{n / t_make:,.0f} steps/s", f"{1e6 * t_make / n:.2f} µs", f"{1e6 * c_make / n:.2f} µs"))
    cp = int(200_000 * a.scale)
    cp_actions = np.random.default_rng(2).integers(0, 2, size=cp).tolist()
    t_cp = median_time(made_env("CartPole-v1", cp_actions, 7), a.repeat)
    rows.append(("gymnasium.make('CartPole-v1'), random actions", f"{cp / t_cp:,.0f} steps/s", f"{1e6 * t_cp / cp:.2f} µs", f"{1e6 * CPU[-1] / cp:.2f} µs"))
    print(f"({n} macro-steps, {episodes} episodes, {n / episodes:.2f} macro-steps per episode)")

    # -- vector environment
    vector_rate = 0.0
    for threads in sorted({1, 2, cores}):
        for envs in (1, 8, 64):
            steps = max(50, int(60_000 * a.scale) // envs)
            t = median_time(vector_env(envs, threads, steps, 3), a.repeat)
            rate = steps * envs / t
            per = steps * envs
            rows.append((f"DribbleVectorEnv, {envs} envs, {threads} thread(s)", f"{rate:,.0f} steps/s", f"{1e6 * t / per:.2f} µs", f"{1e6 * CPU[-1] / per:.2f} µs"))
            if envs == 64 and threads == cores:
                vector_rate = rate

    # -- tile coding, 5-D observations, 32 tilings
    m = int(100_000 * a.scale)
    x = random_observations(m, 4)
    tc = dribble.TileCoder.study_5d()
    tc.indices_batch(x)  # fill the table: the timings below are warm lookups
    t_batch = median_time(lambda: tc.indices_batch(x), a.repeat)
    rows.append(("TileCoder.study_5d().indices_batch, warm table", f"{m / t_batch:,.0f} points/s", f"{1e6 * t_batch / m:.3f} µs", f"{1e6 * CPU[-1] / m:.3f} µs"))
    t_fill = median_time(lambda: dribble.TileCoder.study_5d().indices_batch(x), a.repeat)
    rows.append(("  the same into a fresh table (inserting)", f"{m / t_fill:,.0f} points/s", f"{1e6 * t_fill / m:.3f} µs", f"{1e6 * CPU[-1] / m:.3f} µs"))
    k = min(m, int(20_000 * a.scale))
    points = [x[i] for i in range(k)]

    def singles() -> None:
        ind = tc.indices
        for pt in points:
            ind(pt)

    t_single = median_time(singles, a.repeat)
    rows.append(("TileCoder.study_5d().indices, one point a call", f"{k / t_single:,.0f} points/s", f"{1e6 * t_single / k:.3f} µs", f"{1e6 * CPU[-1] / k:.3f} µs"))
    tiles3 = load_tiles3()
    if tiles3 is not None:
        iht = tiles3.IHT(1 << 23)
        scaled = [([r[1] / 20.0, r[2] / 20.0, r[3] / 20.0, r[4] / 3.0], [int(r[0])]) for r in x[:k]]

        def t3() -> None:
            for f, i in scaled:
                tiles3.tileswrap(iht, 32, f, [18, 18, 18, False], i)

        t3()
        t_t3 = median_time(t3, a.repeat)
        rows.append(("numpy-ml tiles3.tileswrap (pure Python), warm IHT", f"{k / t_t3:,.0f} points/s", f"{1e6 * t_t3 / k:.3f} µs", f"{1e6 * CPU[-1] / k:.3f} µs"))
    else:
        rows.append(("numpy-ml tiles3", "not installed", "", ""))
    try:
        import tile_coder_rs

        tiles = np.array([3, 18, 18, 18, 10], dtype=np.uint32)
        bounds = np.array([[-1.5, 1.5], [0, 360], [0, 360], [0, 360], [0, 30]], dtype=np.float64)
        offsets = np.repeat((np.arange(32) / 32.0)[:, None], 5, axis=1)
        strats = ["clip", "wrap", "wrap", "wrap", "clip"]

        def tcrs() -> None:
            g = tile_coder_rs.get_tc_indices
            for pt in points:
                g(5, tiles, 32, bounds, offsets, strats, pt)

        t_rs = median_time(tcrs, a.repeat)
        rows.append(("tile-coder-rs get_tc_indices (hashless grid), one point a call", f"{k / t_rs:,.0f} points/s", f"{1e6 * t_rs / k:.3f} µs", f"{1e6 * CPU[-1] / k:.3f} µs"))
    except ImportError:
        rows.append(("tile-coder-rs", "not installed", "", ""))

    print()
    print("| what | rate | wall time per item | CPU time per item (all threads) |")
    print("|---|---:|---:|---:|")
    for r in rows:
        print("| " + " | ".join(r) + " |")
    print()
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print(f"vector_steps_per_s: {vector_rate:.0f}")


if __name__ == "__main__":
    main()
