#!/usr/bin/env python3
"""Prints the performance tables of crates/kanerva/README.md from a criterion run of the kanerva bench.

    cargo bench -p dribble-benches --bench kanerva
    python3 scripts/kanerva_tables.py [CRITERION_DIR]   # default: $CARGO_TARGET_DIR/criterion or target/criterion

Each cell is the median of the bench's samples (criterion's estimates.json; criterion names a group's folder
by its name with `/` as `_`). Bold marks the search that `Search::Auto` picks, which the bench names
`<search>+auto` (if a group holds more than one such folder, from runs before the rule changed, the most
recently written). Standard library only.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SEARCHES = ["plain", "scan", "window", "tree"]


def median_ns(base: Path, *parts: str) -> float | None:
    f = base.joinpath(*parts, "new", "estimates.json")
    if not f.exists():
        return None
    return json.loads(f.read_text())["median"]["point_estimate"]


def fmt(ns: float | None) -> str:
    if ns is None:
        return "—"
    if ns < 1000:
        return f"{ns:.0f} ns"
    us = ns / 1000
    return f"{us:.3g} µs" if us < 100 else f"{us:.1f} µs"


def group_medians(base: Path, group: str) -> tuple[dict[str, float | None], str | None]:
    """The median of each search in a group, and the search `Search::Auto` picks (None if no `+auto` folder)."""
    folder = base / group
    autos = sorted(folder.glob("*+auto/new/estimates.json"), key=lambda f: f.stat().st_mtime)
    pick = autos[-1].parent.parent.name.removesuffix("+auto") if autos else None
    t = {s: median_ns(base, group, f"{s}+auto" if s == pick else s) for s in SEARCHES}
    return t, pick


def main() -> int:
    if len(sys.argv) > 1:
        base = Path(sys.argv[1])
    else:
        base = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "criterion"
    if not (base / "kanerva_5d_500_k1").exists():
        print(f"kanerva_tables: no kanerva bench results under {base}", file=sys.stderr)
        return 1
    for d in (5, 12):
        print(f"| {d}-D: prototypes, activation | plain | scan | window | tree | plain / `Auto` |")
        print("|---|---:|---:|---:|---:|---:|")
        for n in (500, 2000, 5000, 20000):
            for a in ("k1", "k10", "r10"):
                t, pick = group_medians(base, f"kanerva_{d}d_{n}_{a}")
                cells = [f"**{fmt(t[s])}**" if s == pick else fmt(t[s]) for s in SEARCHES]
                ratio = (f"{t['plain'] / t[pick]:.1f}×" if pick in t and t["plain"] and t[pick] else "—")
                print(f"| {n:,}, {a} | " + " | ".join(cells) + f" | {ratio} |")
        print()
    rows = [("tile coder, one joint group of 32 tilings", "cmac_joint"),
            ("tile coder, one group of 32 tilings per variable (12 × 32 indices)", "cmac_1d_set"),
            ("Kanerva, 2,000 prototypes, radius (about 10 active)", "kanerva_2000_r10"),
            ("Kanerva, 5,000 prototypes, radius", "kanerva_5000_r10"),
            ("Kanerva, 2,000 prototypes, 10 nearest", "kanerva_2000_k10"),
            ("Kanerva, 5,000 prototypes, 10 nearest", "kanerva_5000_k10")]
    print("| lookup | 5-D | 12-D |")
    print("|---|---:|---:|")
    for label, name in rows:
        five = median_ns(base, "kanerva_vs_cmac_5d", name)
        twelve = median_ns(base, "kanerva_vs_cmac_12d", name)
        print(f"| {label} | {fmt(five) if five else ''} | {fmt(twelve)} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
