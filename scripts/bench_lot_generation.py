"""How long one scene takes to generate, lot layout beside the aisle layout.

    .venv/bin/python scripts/bench_lot_generation.py [--n 100] [--split train]

Self-play draws its scenes on the fly, so a scene's generation is on the actors' critical path.
Scenes are taken round-robin over the nine kind x level cells (index 0, 1, ... of each), timed one
at a time with `time.perf_counter`; the figures are per scene, draws that failed their checks and
were redrawn included (the attempts column says how often that happened).
"""

from __future__ import annotations

import argparse
import collections
import time

import numpy as np

from parkzero.scenario.generator import KINDS, LEVELS, GeneratorConfig, builder


def measure(layout: str, n: int, split: str) -> tuple[np.ndarray, collections.Counter]:
    build = builder(layout)

    config = GeneratorConfig()
    cells = [(k, lv) for k in KINDS for lv in LEVELS]
    times, attempts = [], collections.Counter()
    for i in range(n):
        kind, level = cells[i % len(cells)]
        t0 = time.perf_counter()
        _scenario, numbers = build(kind, level, split, i // len(cells), config)
        times.append(time.perf_counter() - t0)
        attempts[numbers.attempts] += 1
    return np.asarray(times), attempts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100)
    parser.add_argument("--split", default="train")
    args = parser.parse_args()
    print(f"{args.n} scenes per layout, {args.split} split, round-robin over the 9 cells")
    print(f"{'layout':<8}{'median ms':>10}{'p90 ms':>8}{'max ms':>8}  attempts (draws: scenes)")
    for layout in ("aisle", "lot"):
        t, attempts = measure(layout, args.n, args.split)
        hist = ", ".join(f"{k}: {v}" for k, v in sorted(attempts.items()))
        print(
            f"{layout:<8}{1e3 * np.median(t):>10.1f}{1e3 * np.percentile(t, 90):>8.1f}"
            f"{1e3 * t.max():>8.1f}  {hist}"
        )


if __name__ == "__main__":
    main()
