"""The README's result tables, recomputed from the per-scenario rows of `parkzero-bench` runs.

    .venv/bin/python scripts/bench_tables.py TRAINED/results.json [UNTRAINED/results.json]

Prints, hard tier first, then each layout by level (hardest first):
- every planner's success, censored median and p90 time, and median nodes (Hybrid A* expansions,
  MCTS iterations; a miss counts with what it spent up to its limit);
- with a second run (the same scenarios, `checkpoint=none`): trained against untrained MCTS
  (success, quality met, median iterations to quality, censored median), and the iterations of
  the scenarios where both met the quality, paired;
- MCTS's success by the length of the tuned Hybrid A*'s path on the same scene (what limits it).

Censored: a miss counts at its time limit, and MCTS's time is its time to the best baseline's
quality, so no median looks better by dropping failures.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from pathlib import Path

import numpy as np

from parkzero.bench.summary import in_hard_tier

Row = dict
Group = tuple[str, str, Callable[[Row], bool]]

PLANNER_LABELS = {
    "hybrid_astar": "Hybrid A* (paper)",
    "hybrid_astar_tuned": "Hybrid A* tuned",
    "mcts": "MCTS",
}
LEVELS_HARDEST_FIRST = ("extreme", "complex", "normal")
LENGTH_BINS_M = ((0.0, 20.0), (20.0, 35.0), (35.0, 50.0), (50.0, float("inf")))


def load_rows(path: Path) -> list[Row]:
    data = json.loads(Path(path).read_text())
    if not isinstance(data, dict) or "scenarios" not in data:
        raise SystemExit(f"{path}: not a parkzero-bench results.json (no 'scenarios')")
    return data["scenarios"]


def groups(rows: list[Row]) -> list[Group]:
    """The hard tier, then each layout present by level (hardest first) and all of it, then all."""
    out: list[Group] = [("hard tier", "all", in_hard_tier)]
    layouts = sorted({r["layout"] for r in rows}, key=lambda name: (name != "lot", name))
    for lay in layouts:
        for lev in LEVELS_HARDEST_FIRST:
            if any(r["layout"] == lay and r["level"] == lev for r in rows):
                out.append(
                    (lay, lev, lambda r, lay=lay, lev=lev: r["layout"] == lay and r["level"] == lev)
                )
        out.append((lay, "all", lambda r, lay=lay: r["layout"] == lay))
    out.append(("all", "all", lambda r: True))
    return out


def planner_stats(rows: list[Row]) -> dict[str, float]:
    censored = [r["censored_time_s"] for r in rows]
    return {
        "n": len(rows),
        "success": float(np.mean([bool(r["found"]) for r in rows])),
        "median_s": float(np.median(censored)),
        "p90_s": float(np.percentile(censored, 90)),
        "nodes": float(np.median([r["expansions"] for r in rows])),
    }


def quality(rows: list[Row]) -> tuple[int, int, float]:
    """(scenarios where MCTS met the target, scenarios with a target, median iterations then)."""
    with_target = [r for r in rows if r.get("target_cost") is not None]
    met = [r for r in with_target if r["time_to_quality_s"] is not None]
    its = [r["expansions_to_quality"] for r in met if r.get("expansions_to_quality")]
    return len(met), len(with_target), float(np.median(its)) if its else float("nan")


def _num(x: float, digits: int = 3) -> str:
    return "–" if x != x else f"{x:.{digits}f}"


def _bold(label: str) -> str:
    return f"**{label}**" if label == "hard tier" else label


def planners_table(rows: list[Row], mcts_label: str = "MCTS") -> str:
    names = [p for p in PLANNER_LABELS if any(r["planner"] == p for r in rows)]
    labels = {**PLANNER_LABELS, "mcts": mcts_label}
    lines = [
        "| layout | level | n | "
        + " | ".join(f"{labels[p]}: success, median s, p90 s, nodes" for p in names)
        + " |",
        "|" + "---|" * (3 + len(names)),
    ]
    for lay, lev, pred in groups(rows):
        cells, n = [], 0
        for p in names:
            s = planner_stats([r for r in rows if r["planner"] == p and pred(r)])
            n = s["n"]
            cells.append(
                f"{s['success']:.2f}, {_num(s['median_s'])}, {_num(s['p90_s'])}, {int(s['nodes'])}"
            )
        lines.append(f"| {_bold(lay)} | {lev} | {n} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def effect_table(trained: list[Row], untrained: list[Row]) -> str:
    t_rows = [r for r in trained if r["planner"] == "mcts"]
    u_rows = [r for r in untrained if r["planner"] == "mcts"]
    u_by_key = {r["key"]: r for r in u_rows}
    missing = [r["key"] for r in t_rows if r["key"] not in u_by_key]
    if missing:
        raise SystemExit(f"the two runs are not on the same scenarios: {missing[:3]} ...")
    lines = [
        "| layout | level | n | untrained: success, quality met, median iterations to "
        "quality, censored median s | trained: the same | both met: n, median iterations "
        "untrained → trained |",
        "|---|---|---|---|---|---|",
    ]
    for lay, lev, pred in groups(t_rows):
        t = [r for r in t_rows if pred(r)]
        u = [u_by_key[r["key"]] for r in t]
        st, su = planner_stats(t), planner_stats(u)
        qt, nt, it = quality(t)
        qu, nu, iu = quality(u)
        both = [
            (a, b)
            for a, b in zip(t, u, strict=True)
            if a["time_to_quality_s"] is not None and b["time_to_quality_s"] is not None
        ]
        paired = (
            f"{len(both)}, {np.median([b['expansions_to_quality'] for _, b in both]):.0f} → "
            f"{np.median([a['expansions_to_quality'] for a, _ in both]):.0f}"
            if both
            else "0"
        )
        lines.append(
            f"| {_bold(lay)} | {lev} | {st['n']} | {su['success']:.2f}, {qu}/{nu}, "
            f"{_num(iu, 0)}, {_num(su['median_s'])} | {st['success']:.2f}, {qt}/{nt}, "
            f"{_num(it, 0)}, {_num(st['median_s'])} | {paired} |"
        )
    return "\n".join(lines)


def length_table(rows: list[Row], layout: str = "lot") -> str:
    """MCTS's success on `layout` by the length of the tuned Hybrid A*'s path there."""
    tuned = {r["key"]: r for r in rows if r["planner"] == "hybrid_astar_tuned" and r["found"]}
    mcts = [r for r in rows if r["planner"] == "mcts" and r["layout"] == layout]
    lines = [
        f"| tuned Hybrid A*'s path ({layout}) | scenes | MCTS success | MCTS quality met |",
        "|---|---|---|---|",
    ]
    for lo, hi in LENGTH_BINS_M:
        sel = [r for r in mcts if r["key"] in tuned and lo <= tuned[r["key"]]["length_m"] < hi]
        if not sel:
            continue
        label = f"{lo:.0f}–{hi:.0f} m" if hi != float("inf") else f"≥ {lo:.0f} m"
        met = sum(r["time_to_quality_s"] is not None for r in sel)
        found = np.mean([bool(r["found"]) for r in sel])
        lines.append(f"| {label} | {len(sel)} | {found:.2f} | {met}/{len(sel)} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("trained", type=Path, help="results.json of the run with the model")
    ap.add_argument("untrained", type=Path, nargs="?", help="results.json with checkpoint=none")
    args = ap.parse_args(argv)
    trained = load_rows(args.trained)
    print(planners_table(trained, "trained MCTS"), end="\n\n")
    if args.untrained is not None:
        untrained = load_rows(args.untrained)
        print(planners_table(untrained, "untrained MCTS"), end="\n\n")
        print(effect_table(trained, untrained), end="\n\n")
    if any(r["planner"] == "hybrid_astar_tuned" for r in trained):
        print(length_table(trained))


if __name__ == "__main__":
    main()
