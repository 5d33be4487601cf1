"""The README's result tables, recomputed from the per-scenario rows of `parkzero-bench` runs.

    .venv/bin/python scripts/bench_tables.py TRAINED/results.json [UNTRAINED/results.json]

Prints, hard tier first, then each layout by level (hardest first):
- every planner's success, censored median and p90 time, and median nodes (Hybrid A* expansions,
  MCTS iterations; a miss counts with what it spent up to its limit);
- every planner held to the one quality (a baseline's path above the scene's target counts as a
  miss at its limit, as MCTS's does): quality met, censored median and p90;
- with a second run (the same scenarios, `checkpoint=none`): trained against untrained MCTS
  (success, quality met, median iterations to quality, censored median), and the iterations of
  the scenarios where both met the quality, paired;
- MCTS's time over the tuned Hybrid A*'s on the same scene (censored, both): the median and
  geometric mean of the per-scene ratios, steadier than the ratio of medians when the machine's
  speed drifts, with MCTS's median time to its first path;
- with --against OTHER/results.json (the same scenarios, another version or setting): MCTS's
  iterations to quality in this run against the other's, per scene (a miss counts at 50,000,
  the default iteration budget): medians, p90s, and the scenes needing fewer and more;
- MCTS's success by the length of the tuned Hybrid A*'s path on the same scene (what limits it);
- how each planner drives the long lot approaches (tuned path >= 35 m): metres in reverse and
  gear changes, and how many of its paths back down most of the way (>= half the path reversed).

Censored: a miss counts at its time limit, and MCTS's time is its time to the best baseline's
quality, so no median looks better by dropping failures.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from parkzero.composition.statistics import (
    HARD_TIER,
    groups,
    held_stats,
    held_to_quality,
    planner_stats,
    quality_stats,
)

Row = dict

PLANNER_LABELS = {
    "hybrid_astar": "Hybrid A* (paper)",
    "hybrid_astar_tuned": "Hybrid A* tuned",
    "mcts": "MCTS",
}
LENGTH_BINS_M = ((0.0, 20.0), (20.0, 35.0), (35.0, 50.0), (50.0, float("inf")))


def load_rows(path: Path) -> list[Row]:
    data = json.loads(Path(path).read_text())
    if not isinstance(data, dict) or "scenarios" not in data:
        raise SystemExit(f"{path}: not a parkzero-bench results.json (no 'scenarios')")
    return data["scenarios"]


def _num(x: float | None, digits: int = 3) -> str:
    return "–" if x is None else f"{x:.{digits}f}"


def _bold(label: str) -> str:
    return f"**{label}**" if label == HARD_TIER else label


def _planner(s: dict) -> str:
    """success, censored median, censored p90, median nodes ("–": no row of it here)"""
    if not s["n"]:
        return "–"
    return (
        f"{s['success_rate']:.2f}, {_num(s['censored_median_s'])}, {_num(s['censored_p90_s'])}, "
        f"{int(s['median_expansions'])}"
    )


def planners_table(rows: list[Row], mcts_label: str = "MCTS") -> str:
    names = [p for p in PLANNER_LABELS if any(r["planner"] == p for r in rows)]
    labels = {**PLANNER_LABELS, "mcts": mcts_label}
    lines = [
        "| layout | level | n | "
        + " | ".join(f"{labels[p]}: success, median s, p90 s, nodes" for p in names)
        + " |",
        "|" + "---|" * (3 + len(names)),
    ]
    for (lay, lev), rs in groups(rows).items():
        stats = [planner_stats([r for r in rs if r["planner"] == p]) for p in names]
        cells = [_planner(s) for s in stats]
        lines.append(f"| {_bold(lay)} | {lev} | {stats[-1]['n']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def same_quality_table(rows: list[Row]) -> str:
    """Every planner held to the scene's quality target (statistics.held_to_quality): paths that
    met it, censored median and p90; the baselines are otherwise timed to their first path."""
    names = [p for p in PLANNER_LABELS if any(r["planner"] == p for r in rows)]
    lines = [
        "| layout | level | n | "
        + " | ".join(f"{PLANNER_LABELS[p]}: quality met, median s, p90 s" for p in names)
        + " |",
        "|" + "---|" * (3 + len(names)),
    ]
    for (lay, lev), rs in groups(held_to_quality(rows)).items():
        cells = []
        for p in names:
            s = held_stats([r for r in rs if r["planner"] == p])
            cells.append(
                f"{s['quality_met']}/{s['n']}, {_num(s['censored_median_s'])}, "
                f"{_num(s['censored_p90_s'])}"
            )
        n = len({r["key"] for r in rs})
        lines.append(f"| {_bold(lay)} | {lev} | {n} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _effect(s: dict, q: dict) -> str:
    """success, quality met / with a target, median iterations to quality, censored median"""
    return (
        f"{s['success_rate']:.2f}, {q['quality_met']}/{q['with_target']}, "
        f"{_num(q['median_iterations_to_quality'], 0)}, {_num(s['censored_median_s'])}"
    )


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
    for (lay, lev), t in groups(t_rows).items():
        u = [u_by_key[r["key"]] for r in t]
        st, su = planner_stats(t), planner_stats(u)
        qt, qu = quality_stats(t), quality_stats(u)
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
            f"| {_bold(lay)} | {lev} | {st['n']} | {_effect(su, qu)} | {_effect(st, qt)} "
            f"| {paired} |"
        )
    return "\n".join(lines)


def _by_key(rows: list[Row], planner: str) -> dict[str, Row]:
    return {r["key"]: r for r in rows if r["planner"] == planner}


def ratio_table(rows: list[Row]) -> str:
    """MCTS's censored time over the tuned Hybrid A*'s on each scene both ran: the ratios'
    median and geometric mean, the ratio of the medians, and MCTS's median time to its first
    path against the tuned planner's median."""
    mcts, tuned = _by_key(rows, "mcts"), _by_key(rows, "hybrid_astar_tuned")
    both = [r for r in rows if r["planner"] == "mcts" and r["key"] in tuned]
    lines = [
        "| layout | level | n | per-scene MCTS / tuned: median, geometric mean | ratio of "
        "medians | MCTS's first path: median s (tuned median s) |",
        "|---|---|---|---|---|---|",
    ]
    for (lay, lev), rs in groups(both).items():
        m = np.array([mcts[r["key"]]["censored_time_s"] for r in rs])
        t = np.array([tuned[r["key"]]["censored_time_s"] for r in rs])
        first = [mcts[r["key"]]["time_to_first_s"] for r in rs]
        first_s = np.array([x if x is not None else mcts[r["key"]]["time_limit_s"]
                            for x, r in zip(first, rs, strict=True)])  # fmt: skip
        ratio = m / t
        lines.append(
            f"| {_bold(lay)} | {lev} | {len(rs)} | {np.median(ratio):.2f}, "
            f"{np.exp(np.mean(np.log(ratio))):.2f} | {np.median(m) / np.median(t):.2f} "
            f"| {np.median(first_s):.4f} ({np.median(t):.4f}) |"
        )
    return "\n".join(lines)


MISSED_ITERATIONS = 50_000  # mcts.max_expansions' default: what a miss counts as


def _iterations(r: Row) -> int:
    its = r["expansions_to_quality"]
    return MISSED_ITERATIONS if its is None else int(its)


def paired_table(rows: list[Row], other: list[Row]) -> str:
    """MCTS's iterations to quality per scene, this run against another on the same scenes:
    medians and p90s (a miss counts at MISSED_ITERATIONS) and the scenes each needed fewer on.
    Scenes without a target in this run (no baseline path) are left out."""
    mine, theirs = _by_key(rows, "mcts"), _by_key(other, "mcts")
    missing = [k for k in mine if k not in theirs]
    if missing:
        raise SystemExit(f"the two runs are not on the same scenarios: {missing[:3]} ...")
    held = [r for r in mine.values() if r["target_cost"] is not None]
    lines = [
        "| layout | level | n | quality met: this, other | iterations to quality, this: "
        "median, p90 | other: median, p90 | fewer here / more here |",
        "|---|---|---|---|---|---|---|",
    ]
    for (lay, lev), rs in groups(held).items():
        a = np.array([_iterations(r) for r in rs])
        b = np.array([_iterations(theirs[r["key"]]) for r in rs])
        met_a = sum(r["expansions_to_quality"] is not None for r in rs)
        met_b = sum(theirs[r["key"]]["expansions_to_quality"] is not None for r in rs)
        lines.append(
            f"| {_bold(lay)} | {lev} | {len(rs)} | {met_a}, {met_b} | {np.median(a):.0f}, "
            f"{np.quantile(a, 0.9):.0f} | {np.median(b):.0f}, {np.quantile(b, 0.9):.0f} "
            f"| {int((a < b).sum())} / {int((a > b).sum())} |"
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


def driving_table(rows: list[Row], layout: str = "lot", min_length_m: float = 35.0) -> str:
    """Each planner's paths on the `layout` scenes whose tuned Hybrid A* path is at least
    min_length_m long: median metres reversed and gear changes, and the paths reversed for at
    least half their length (a car backing down an aisle to the spot). Rows from before the
    reverse_length_m field are refused by name."""
    tuned = {r["key"]: r for r in rows if r["planner"] == "hybrid_astar_tuned" and r["found"]}
    keys = {k for k, r in tuned.items() if r["layout"] == layout and r["length_m"] >= min_length_m}
    lines = [
        f"| planner ({layout}, tuned path ≥ {min_length_m:.0f} m) | paths | median m reversed "
        "| median gear changes | reversed ≥ half the path |",
        "|---|---|---|---|---|",
    ]
    for planner, label in PLANNER_LABELS.items():
        sel = [r for r in rows if r["planner"] == planner and r["key"] in keys and r["found"]]
        if not sel:
            continue
        if any(r.get("reverse_length_m") is None for r in sel):
            raise SystemExit("rows without reverse_length_m: rerun the benchmark on this version")
        back = [r["reverse_length_m"] for r in sel]
        mostly = sum(r["reverse_length_m"] >= 0.5 * r["length_m"] for r in sel)
        lines.append(
            f"| {label} | {len(sel)} | {np.median(back):.1f} "
            f"| {np.median([r['gear_changes'] for r in sel]):.0f} | {mostly}/{len(sel)} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("trained", type=Path, help="results.json of the run with the model")
    ap.add_argument("untrained", type=Path, nargs="?", help="results.json with checkpoint=none")
    ap.add_argument(
        "--against", type=Path, help="results.json of another run to pair MCTS's iterations with"
    )
    args = ap.parse_args(argv)
    trained = load_rows(args.trained)
    print(planners_table(trained, "trained MCTS"), end="\n\n")
    if any(r["planner"] == "mcts" for r in trained):
        print(same_quality_table(trained), end="\n\n")
    if args.untrained is not None:
        untrained = load_rows(args.untrained)
        print(planners_table(untrained, "untrained MCTS"), end="\n\n")
        print(effect_table(trained, untrained), end="\n\n")
    has_mcts = any(r["planner"] == "mcts" for r in trained)
    if has_mcts and any(r["planner"] == "hybrid_astar_tuned" for r in trained):
        print(ratio_table(trained), end="\n\n")
    if args.against is not None:
        print(paired_table(trained, load_rows(args.against)), end="\n\n")
    if any(r["planner"] == "hybrid_astar_tuned" for r in trained):
        print(length_table(trained), end="\n\n")
        if all("reverse_length_m" in r for r in trained):
            print(driving_table(trained))


if __name__ == "__main__":
    main()
