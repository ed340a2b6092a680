#!/usr/bin/env python3
"""The learners' benchmark of docs/benchmark.md: the Sarsa set-ups, run by the `dribble` CLI.

For each set-up (an experiment file and its variants) and each budget of training episodes,
runs the protocol (`dribble reproduce`: 5 runs per variant from the protocol's seeds, greedy
test on the 10,000 fixed configurations), re-tests the same trained runs on 10,000 held-out
configurations (config seed 5150, on a copy of the folder, so the runs are reused), and writes
one JSON line per set-up, variant and budget: test and held-out win and timeout rates (mean
and sd of the runs), training episodes and environment steps (macro-actions, summed from
the runs' log.csv), the protocol's wall time and its CPU time (user + system, of the whole
command: training and the fixed test).

    python3 scripts/benchmark.py [--episodes 50000 500000] [--out results/benchmark]
                                 [--only NAME ...] [--threads N]
    python3 scripts/benchmark.py --table results/benchmark/benchmark.jsonl [more.jsonl ...]
    python3 scripts/benchmark.py --speed 3 [--only NAME ...]

The second form prints the Markdown table of docs/benchmark.md from JSON lines (these and
the Stable-Baselines3 ones of crates/dribble-py/benchmarks/sb3_dribble.py). The third prints
its speed table: the CPU time of `dribble train --episodes 50000 --seed 1` with each 5-D
set-up's file, in rounds that run every set-up once (interleaved, so that a change in the
machine's load reaches them alike), the median per set-up and its ratio to the CMAC's. Needs
only Python's standard library and a release build of the CLI (built first with cargo).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# name, experiment file (None: the study's defaults), variants, what it is.
SETUPS = [
    ("study", None, ["5d", "1d"], "the study's learner: Sarsa(λ) over CMACs"),
    ("beyond", "docs/experiments/beyond.toml", ["5d", "1d"], "Sarsa over CMACs, the beyond set-up"),
    ("kanerva_study", "docs/experiments/kanerva_study.toml", ["5d"], "Sarsa over Kanerva coding, the study's state"),
    ("kanerva_study_fast", "docs/experiments/kanerva_study_fast.toml", ["5d"], "Sarsa over Kanerva coding, the study's state, coarser"),
    ("kanerva_study_annealed", "docs/experiments/kanerva_study_annealed.toml", ["5d"], "Sarsa over Kanerva coding, the study's state, coarser, ε and α annealed"),
    ("kanerva_wide", "docs/experiments/kanerva_wide.toml", ["5d"], "Sarsa over Kanerva coding, a wide state"),
    ("kanerva_long", "docs/experiments/kanerva_long.toml", ["5d"], "Sarsa over Kanerva coding, a wide state, long kicks"),
    ("shaping", "docs/experiments/shaping.toml", ["5d"], "shaped Sarsa over the 5-D CMAC"),
]
HELD_OUT_SEED = 5150


def dribble() -> Path:
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    subprocess.run(
        ["cargo", "build", "--release", "--locked", "-q", "-p", "dribble-cli"],
        cwd=ROOT,
        check=True,
    )
    return target / "release" / "dribble"


def timed(cmd: list[str]) -> tuple[float, float]:
    """Runs a command; its wall time and its CPU time (user + system of its children)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.monotonic()
    print("+", " ".join(cmd), file=sys.stderr, flush=True)
    subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    wall = time.monotonic() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def steps(folder: Path, variant: str) -> list[int]:
    """Environment steps (decisions) of each run's training."""
    out = []
    for log in sorted((folder / "runs" / variant).glob("run*/log.csv")):
        with log.open() as f:
            out.append(sum(int(r["decisions"]) for r in csv.DictReader(f)))
    return out


def run_setup(exe: Path, name: str, file: str | None, variants: list[str], what: str,
              episodes: int, out: Path, threads: int | None) -> list[dict]:
    folder = out / f"{name}-{episodes}"
    cmd = [str(exe), "reproduce", "--out", str(folder), "--episodes", str(episodes),
           "--variants", ",".join(variants)]
    if file:
        cmd += ["--config", file]
    if threads:
        cmd += ["--threads", str(threads)]
    wall, cpu = timed(cmd)
    held = out / f"{name}-{episodes}-heldout"
    if held.exists():
        shutil.rmtree(held)
    shutil.copytree(folder, held)
    timed(cmd[:2] + ["--out", str(held)] + cmd[4:] + ["--config-seed", str(HELD_OUT_SEED)])
    fixed = json.loads((folder / "summary.json").read_text())
    heldout = json.loads((held / "summary.json").read_text())
    rows = []
    for v in variants:
        f, h = fixed["variants"][v], heldout["variants"][v]
        s = steps(folder, v)
        rows.append({
            "learner": f"{name} {v}",
            "what": what,
            "command": " ".join(["dribble"] + cmd[1:]).replace(str(folder), f"results/benchmark/{folder.name}"),
            "runs": len(f["test_win"]),
            "episodes": episodes,
            "env_steps_mean": statistics.mean(s),
            "wall_s": round(wall, 1),
            "cpu_s": round(cpu, 1),
            "threads": fixed.get("threads"),
            "train_win_mean": f["train_win_mean"],
            "test_win": f["test_win"],
            "test_win_mean": f["test_win_mean"],
            "test_win_sd": f["test_win_sd"],
            "test_timeout_mean": f["test_timeout_mean"],
            "heldout_win": h["test_win"],
            "heldout_win_mean": h["test_win_mean"],
            "heldout_win_sd": h["test_win_sd"],
            "heldout_timeout_mean": h["test_timeout_mean"],
        })
    return rows


def pct(x: float) -> str:
    return f"{100 * x:.1f}"


def sb3_rows(lines: list[dict]) -> list[dict]:
    """Stable-Baselines3 lines (crates/dribble-py/benchmarks/sb3_dribble.py) as table rows:
    the complete runs of each algorithm and budget together, an incomplete run alone."""
    groups: dict[tuple, list[dict]] = {}
    for r in lines:
        if r.get("test", {}).get("episodes", 0) < 10000:
            continue  # a speed probe on part of the test set
        key = (r["algo"], r.get("episode_budget", r["episodes"]), r.get("complete", True), r["seed"] if not r.get("complete", True) else None)
        groups.setdefault(key, []).append(r)
    rows = []
    for (algo, budget, complete, _), rs in sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1], not kv[0][2])):
        def ms(xs: list[float]) -> tuple[float, float]:
            return statistics.mean(xs), (statistics.stdev(xs) if len(xs) > 1 else 0.0)
        tw, tsd = ms([r["test_win_pct"] / 100 for r in rs])
        hw, hsd = ms([r["heldout_win_pct"] / 100 for r in rs])
        name = f"SB3 {algo.upper()}" + ("" if complete else f" (stopped at {rs[0]['episodes']:,} episodes)")
        rows.append({
            "learner": name,
            "runs": len(rs),
            "episodes": budget if complete else rs[0]["episodes"],
            "env_steps_mean": statistics.mean(r["env_steps"] for r in rs),
            "wall_s": sum(r["train_wall_s"] for r in rs),
            "cpu_s": sum(r["train_cpu_s"] for r in rs),
            "test_win_mean": tw, "test_win_sd": tsd,
            "test_timeout_mean": statistics.mean(r["test_timeout_pct"] / 100 for r in rs),
            "heldout_win_mean": hw, "heldout_win_sd": hsd,
            "heldout_timeout_mean": statistics.mean(r["heldout_timeout_pct"] / 100 for r in rs),
        })
    return rows


def table(paths: list[str]) -> str:
    rows, sb3 = [], []
    for p in paths:
        for line in Path(p).read_text().splitlines():
            if line.strip():
                r = json.loads(line)
                (sb3 if "algo" in r else rows).append(r)
    rows += sb3_rows(sb3)
    out = [
        "| learner | runs | training episodes | env steps per run | wall s | CPU s | test win % (mean ± sd) | test timeouts % | held-out win % (mean ± sd) | held-out timeouts % |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    def spread(r: dict, which: str) -> str:
        mean = r[f"{which}_win_mean"]
        # One run has no spread to show.
        return pct(mean) if r["runs"] == 1 else f"{pct(mean)} ± {pct(r[f'{which}_win_sd'])}"

    for r in rows:
        out.append(
            f"| {r['learner']} | {r['runs']} | {r['episodes']:,} | {r['env_steps_mean']:,.0f} | "
            f"{r['wall_s']:,.0f} | {r['cpu_s']:,.0f} | "
            f"{spread(r, 'test')} | {pct(r['test_timeout_mean'])} | "
            f"{spread(r, 'heldout')} | {pct(r['heldout_timeout_mean'])} |"
        )
    return "\n".join(out)


def speed(exe: Path, rounds: int, only: list[str] | None, out: Path) -> str:
    """The speed table: CPU seconds of one 50,000-episode training per 5-D set-up, `rounds` interleaved."""
    setups = [(n, f) for n, f, v, _ in SETUPS if "5d" in v and (not only or n in only)]
    cpu: dict[str, list[float]] = {n: [] for n, _ in setups}
    for _ in range(rounds):
        for name, file in setups:
            cmd = [str(exe), "train", "--episodes", "50000", "--seed", "1", "--force",
                   "--out", str(out / "speed" / name)]
            cmd += ["--config", file] if file else ["--variant", "5d"]
            cpu[name].append(timed(cmd)[1])
    base = statistics.median(cpu[setups[0][0]])
    rows = ["| set-up | CPU s (%d rounds) | median | episodes/s of CPU | CPU ÷ the first's |" % rounds,
            "|---|---|---|---|---|"]
    for name, file in setups:
        m = statistics.median(cpu[name])
        label = Path(file).name if file else "5-D CMAC (`--variant 5d`)"
        rows.append(f"| {label} | {', '.join(f'{c:.2f}' for c in cpu[name])} | {m:.2f} | "
                    f"{round(50000 / m, -2):,.0f} | {m / base:.1f} |")
    return "\n".join(rows)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, nargs="+", default=[50000, 500000])
    ap.add_argument("--out", default="results/benchmark")
    ap.add_argument("--only", nargs="+", help="set-up names: " + ", ".join(s[0] for s in SETUPS))
    ap.add_argument("--threads", type=int)
    ap.add_argument("--table", nargs="+", metavar="JSONL", help="print the Markdown table of these JSON lines")
    ap.add_argument("--speed", type=int, metavar="ROUNDS", help="print the speed table from this many rounds")
    a = ap.parse_args()
    if a.table:
        print(table(a.table))
        return 0
    names = {s[0] for s in SETUPS}
    for n in a.only or []:
        if n not in names:
            ap.error(f"unknown set-up {n!r}: expected one of {', '.join(sorted(names))}")
    if a.speed is not None and a.speed < 1:
        ap.error("--speed needs at least 1 round")
    out = ROOT / a.out
    out.mkdir(parents=True, exist_ok=True)
    exe = dribble()
    if a.speed:
        print(speed(exe, a.speed, a.only, out))
        return 0
    lines = out / "benchmark.jsonl"
    for episodes in a.episodes:
        for name, file, variants, what in SETUPS:
            if a.only and name not in a.only:
                continue
            if file and not (ROOT / file).exists():
                print(f"benchmark: {file} does not exist", file=sys.stderr)
                return 1
            for row in run_setup(exe, name, file, variants, what, episodes, out, a.threads):
                with lines.open("a") as f:
                    f.write(json.dumps(row) + "\n")
                print(json.dumps(row), flush=True)
    print(f"benchmark: wrote {lines}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
