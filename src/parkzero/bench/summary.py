"""Summaries of benchmark rows: success, planning-time percentiles, MCTS / Hybrid A* time ratios
(the statistics themselves are composition.statistics', shared with the training evaluation)."""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np

from parkzero.composition.statistics import (
    ALL,
    groups,
    held_stats,
    held_to_quality,
    layout_of,
    median,
    percentile,
    planner_stats,
    quality_stats,
    ratio,
    success_rate,
)


def _stats(rows: list[dict], time_key: str = "planning_time_s") -> dict:
    """Success over all rows; times and cost over the rows that found a path (uncensored)."""
    found = [r for r in rows if r["found"]]
    times = [r[time_key] for r in found if r.get(time_key) is not None]
    return {
        "n": len(rows),
        "success_rate": success_rate(rows),
        "median_time_s": median(times),
        "p10_time_s": percentile(times, 10),
        "p90_time_s": percentile(times, 90),
        "median_cost": median([r["cost"] for r in found]),
    }


def _finite_or_none(value: float | None) -> float | None:
    return value if value is not None and math.isfinite(value) else None


def ratios(rows: list[dict], epsilon: float) -> dict:
    """Per scenario: MCTS time-to-quality / Hybrid A* planning time, where both are defined."""
    by = defaultdict(dict)
    for r in rows:
        by[(r["scenario"], r["discretisation"])][r["planner"]] = r
    per, cost_ratio, quality_met = [], [], 0
    both = 0
    censored = []  # time-to-quality on every scenario Hybrid A* solved; a miss never gets there
    for pair in by.values():
        h, m = pair.get("hybrid_astar"), pair.get("mcts")
        if not (h and m and h["found"]):
            continue
        both += 1
        if m["found"] and m["cost"] is not None:
            cost_ratio.append(m["cost"] / h["cost"])
        ttq = m.get("time_to_quality_s")
        censored.append(math.inf if ttq is None else ttq)
        if ttq is not None:
            quality_met += 1
            per.append(ttq / h["planning_time_s"])
    ha_times = [
        p["hybrid_astar"]["planning_time_s"]
        for p in by.values()
        if p.get("hybrid_astar") and p["hybrid_astar"]["found"]
    ]
    mq_times = [
        p["mcts"]["time_to_quality_s"]
        for p in by.values()
        if p.get("mcts") and p["mcts"].get("time_to_quality_s") is not None
    ]
    return {
        "epsilon": epsilon,
        "scenarios_hybrid_astar_found": both,
        "mcts_met_quality": quality_met,
        "median_ratio_per_scenario": median(per),
        # The paper's headline: MCTS median time-to-quality over Hybrid A*'s median planning time.
        "ratio_of_medians": ratio(median(mq_times), median(ha_times)),
        # The same over every scenario Hybrid A* solved, an MCTS miss counted as never: a worse
        # quality rate cannot look faster. None (strict JSON has no infinity) once the median
        # scenario is a miss.
        "ratio_of_medians_censored": _finite_or_none(ratio(median(censored), median(ha_times))),
        "mean_cost_ratio": float(np.mean(cost_ratio)) if cost_ratio else None,
    }


BASELINES = ("hybrid_astar", "hybrid_astar_tuned")


def comparison(rows: list[dict]) -> list[dict]:
    """MCTS against each Hybrid A* baseline, in statistics.groups' order (the hard tier first,
    then by layout and level): success, the censored median time (a miss at its time limit; MCTS
    to the quality of the best baseline path), their ratio, and MCTS's iterations to that quality.

    Rows of the paper's baseline and MCTS at the first discretisation only (the shared one)."""
    rows = _first_discretisation(rows)
    out = []
    for (layout, level), rs in groups(rows).items():
        by_planner: dict[str, list[dict]] = defaultdict(list)
        for r in rs:
            by_planner[r["planner"]].append(r)
        entry: dict = {"layout": layout, "level": level, "n": len({r["scenario"] for r in rs})}
        for planner, prs in sorted(by_planner.items()):
            entry[planner] = planner_stats(prs)
        if "mcts" in by_planner:
            entry["mcts"].update(quality_stats(by_planner["mcts"]))
            _add_ratios(entry)
        out.append(entry)
    return out


def _add_ratios(entry: dict) -> None:
    """entry's ratio_vs_<baseline>: MCTS's censored median over each baseline's there."""
    for base in BASELINES:
        if base in entry:
            r = ratio(entry["mcts"]["censored_median_s"], entry[base]["censored_median_s"])
            if r is not None:
                entry[f"ratio_vs_{base}"] = r


def _first_discretisation(rows: list[dict]) -> list[dict]:
    """The rows of the paper's baseline and MCTS at their first discretisation (the shared one),
    and every other planner's."""
    first = {}
    for r in rows:
        if r["planner"] in ("hybrid_astar", "mcts"):
            first.setdefault(r["planner"], r["discretisation"])
    return [r for r in rows if r["discretisation"] == first.get(r["planner"], r["discretisation"])]


def same_quality(rows: list[dict]) -> list[dict]:
    """Every planner held to the one quality (statistics.held_to_quality: a baseline's path that
    costs more than the scene's target counts as a miss at its time limit, as MCTS's does), in
    statistics.groups' order: per planner the paths that met it, the censored median and p90,
    and MCTS's ratios of medians to each baseline. `comparison` times each baseline to its own
    first path instead; this is the same rule for all."""
    held = held_to_quality(_first_discretisation(rows))
    out = []
    for (layout, level), rs in groups(held).items():
        entry: dict = {"layout": layout, "level": level, "n": len({r["scenario"] for r in rs})}
        for planner in sorted({r["planner"] for r in rs}):
            entry[planner] = held_stats([r for r in rs if r["planner"] == planner])
        if "mcts" in entry:
            _add_ratios(entry)
        out.append(entry)
    return out


def summarise(rows: list[dict], epsilon: float) -> dict:
    by_group = defaultdict(list)
    for r in rows:
        for lay in {ALL, layout_of(r)}:
            for kind in (ALL, r["kind"]):
                for level in (ALL, r["level"]):
                    by_group[(r["planner"], r["discretisation"], lay, kind, level)].append(r)
    table = []
    for (planner, disc, layout, kind, level), rs in sorted(by_group.items()):
        entry = {
            "planner": planner,
            "discretisation": disc,
            "layout": layout,
            "kind": kind,
            "level": level,
            **_stats(rs),
        }
        if planner == "mcts":
            entry["median_time_to_quality_s"] = _stats(rs, "time_to_quality_s")["median_time_s"]
            entry["median_time_to_first_s"] = _stats(rs, "time_to_first_s")["median_time_s"]
        table.append(entry)
    return {
        "groups": table,
        "comparison": comparison(rows),
        "same_quality": same_quality(rows),
        "ratio": ratios(rows, epsilon),
        "invalid_paths": sum(1 for r in rows if r["path_ok"] is False),
    }


def _fmt(v, digits=3):
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return str(v)


def _table(head: list[str], entries: list[dict], cells) -> list[str]:
    """A markdown table of entries: layout, level, n, then head's columns, cells(entry) each."""
    head = ["layout", "level", "n", *head]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for e in entries:
        lines.append("| " + " | ".join([e["layout"], e["level"], str(e["n"]), *cells(e)]) + " |")
    return lines


def comparison_markdown(entries: list[dict]) -> list[str]:
    """The comparison as a table: per layout and level (the hard tier first), each planner's
    success and censored median time, MCTS's ratios to the baselines and iterations to quality."""
    planners = [p for p in (*BASELINES, "mcts") if any(p in e for e in entries)]
    if not planners:
        return []
    bases = [b for b in BASELINES if b in planners]
    head = [c for p in planners for c in (f"{p} success", f"{p} censored median s")]
    if "mcts" in planners:
        head += ["MCTS quality met", "MCTS median iterations to quality"]
        head += [f"ratio vs {b}" for b in bases]

    def cells(e: dict) -> list[str]:
        cols = []
        for p in planners:
            s = e.get(p, {})
            cols += [_fmt(s.get("success_rate"), 2), _fmt(s.get("censored_median_s"))]
        if "mcts" in planners:
            m = e.get("mcts", {})
            cols += [
                f"{m.get('quality_met', 0)}/{m.get('with_target', 0)}",
                _fmt(m.get("median_iterations_to_quality"), 0),
            ]
            cols += [_fmt(e.get(f"ratio_vs_{b}")) for b in bases]
        return cols

    return _table(head, entries, cells)


def same_quality_markdown(entries: list[dict]) -> list[str]:
    """same_quality as a table: per layout and level, each planner's paths that met the one
    quality, its censored median and p90, and MCTS's ratios of medians."""
    planners = [p for p in (*BASELINES, "mcts") if any(p in e for e in entries)]
    if "mcts" not in planners:
        return []
    bases = [b for b in BASELINES if b in planners]
    head = [c for p in planners for c in (f"{p} quality met", f"{p} median s", f"{p} p90 s")]
    head += [f"ratio vs {b}" for b in bases]

    def cells(e: dict) -> list[str]:
        cols = []
        for p in planners:
            s = e.get(p, {})
            cols += [
                f"{s.get('quality_met', 0)}/{s.get('n', 0)}",
                _fmt(s.get("censored_median_s")),
                _fmt(s.get("censored_p90_s")),
            ]
        return cols + [_fmt(e.get(f"ratio_vs_{b}")) for b in bases]

    return _table(head, entries, cells)


def markdown(summary: dict, header: str = "") -> str:
    compared = comparison_markdown(summary.get("comparison", []))
    held = same_quality_markdown(summary.get("same_quality", []))
    lines = [
        header,
        "",
        *(
            [
                "Censored medians: a miss counts at its time limit; MCTS's time is to the quality "
                "of the best baseline path (C_path within 1 + epsilon of it).",
                "",
                *compared,
                "",
            ]
            if compared
            else []
        ),
        *(
            [
                "Every planner held to that quality: a baseline's path that costs more than "
                "(1 + epsilon) x the best baseline path counts as a miss at its time limit, as "
                "MCTS's does.",
                "",
                *held,
                "",
            ]
            if held
            else []
        ),
        "| planner | discretisation | layout | kind | level | n | success | median s | p10 s | "
        "p90 s | median time-to-quality s | median cost |",
        "|" + "---|" * 12,
    ]
    for g in summary["groups"]:
        lines.append(
            "| "
            + " | ".join(
                [
                    g["planner"],
                    g["discretisation"],
                    g.get("layout", "all"),
                    g["kind"],
                    g["level"],
                    str(g["n"]),
                    _fmt(g["success_rate"], 2),
                    _fmt(g["median_time_s"]),
                    _fmt(g["p10_time_s"]),
                    _fmt(g["p90_time_s"]),
                    _fmt(g.get("median_time_to_quality_s")),
                    _fmt(g["median_cost"], 1),
                ]
            )
            + " |"
        )
    r = summary["ratio"]
    lines += [
        "",
        f"MCTS vs Hybrid A* (quality: cost <= (1 + {r['epsilon']}) x Hybrid A*'s): "
        f"met on {r['mcts_met_quality']} of {r['scenarios_hybrid_astar_found']} scenarios Hybrid A* "
        f"solved; median per-scenario time ratio {_fmt(r['median_ratio_per_scenario'])}; "
        f"ratio of medians {_fmt(r['ratio_of_medians'])} "
        f"({_fmt(r.get('ratio_of_medians_censored'))} with misses counted as never); mean cost ratio "
        f"{_fmt(r['mean_cost_ratio'])}.",
        f"Paths failing the independent check: {summary['invalid_paths']}.",
        "",
    ]
    return "\n".join(lines)
