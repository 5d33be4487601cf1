"""Self-play's curriculum: the mix of (layout, level) cells moves towards the cells the current
model fails, with a floor share per cell so that none is starved. Kinds stay round-robin in each
cell.

Inputs (``train.curriculum.inputs``), each a failure in [0, 1] per cell:
- `eval`: the latest evaluation's, 1 - the share of a cell's scenarios where MCTS met the quality
  (or `censored_time`: the cell's censored median MCTS time over the time limit);
- `selfplay`: 1 - the share of the cell's last `window_episodes` self-play episodes that found a
  path.

A cell an input has not seen yet takes that input's mean over the cells it has seen; a cell's
failure is the mean of its inputs; its share is floor + (1 - cells x floor) x failure^power /
sum(failure^power), the same for all while nothing is known. The mix is a pure function of these
rates, updated every `every_steps` learner steps and after each evaluation; self-play draws its
cells from it by largest deficit (no randomness), so the run is deterministic given its seed and
the rates it observed. Everything is plain data, saved in the checkpoint meta (`state`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from parkzero.composition import statistics
from parkzero.distributed.settings import CurriculumConfig
from parkzero.distributed.tasks import cell_key
from parkzero.scenario.sets import ScenarioSpec, as_kind, as_layout, as_level


def combined_failure(
    inputs: Sequence[Mapping[str, float]], cells: Sequence[str]
) -> dict[str, float] | None:
    """Per cell, the mean over the inputs that have seen any cell; a cell an input has not seen
    takes that input's mean. None while no input has seen anything."""
    filled = []
    for observed in inputs:
        seen = [observed[c] for c in cells if c in observed]
        if not seen:
            continue
        mean = float(np.mean(seen))
        filled.append([float(observed.get(c, mean)) for c in cells])
    if not filled:
        return None
    return dict(zip(cells, np.mean(np.array(filled), axis=0).tolist(), strict=True))


def compute_mix(
    failure: Mapping[str, float] | None, cells: Sequence[str], floor: float, power: float
) -> dict[str, float]:
    """The share of each cell: floor + (1 - n floor) x failure^power / sum(failure^power);
    uniform without failures, or where every cell's is 0."""
    n = len(cells)
    if failure is None:
        return {c: 1.0 / n for c in cells}
    weight = np.array([max(0.0, float(failure[c])) ** power for c in cells])
    total = weight.sum()
    if total <= 0:
        return {c: 1.0 / n for c in cells}
    share = floor + (1.0 - n * floor) * weight / total
    return dict(zip(cells, share.tolist(), strict=True))


def eval_failure(rows: Iterable[Mapping], measure: str = "quality") -> dict[str, float]:
    """An evaluation's failure per (layout, level) cell: 1 - the share of its scenarios where
    MCTS met the quality (found a path, where no baseline did: statistics.reached), or its
    censored median over the time limit."""
    out = {}
    for (layout, level), rs in statistics.by_cell(rows).items():
        if measure == "censored_time":
            failure = statistics.median([r["censored_time_s"] / r["time_limit_s"] for r in rs])
        else:
            failure = 1.0 - float(np.mean([statistics.reached(r) for r in rs]))
        out[cell_key(layout, level)] = float(failure)
    return out


@dataclass
class Curriculum:
    """The mix, its inputs and the draw's bookkeeping (all restored on resume)."""

    cfg: CurriculumConfig
    layouts: tuple[str, ...]
    levels: tuple[str, ...]
    kinds: tuple[str, ...]
    mix: dict[str, float] = field(default_factory=dict)
    eval_failure: dict[str, float] = field(default_factory=dict)  # the latest evaluation's
    windows: dict[str, list[int]] = field(default_factory=dict)  # 1: the episode found a path
    assigned: dict[str, int] = field(default_factory=dict)  # episodes drawn since the update
    next_kind: dict[str, int] = field(default_factory=dict)  # round-robin position per cell
    updated_at_step: int = -1

    @staticmethod
    def of(cfg: CurriculumConfig, layouts, levels, kinds) -> Curriculum:
        c = Curriculum(
            cfg,
            tuple(dict.fromkeys(as_layout(x) for x in layouts)),
            tuple(dict.fromkeys(as_level(x).value for x in levels)),
            tuple(dict.fromkeys(as_kind(x).value for x in kinds)),
        )
        c.mix = compute_mix(None, c.cells, cfg.floor, cfg.power)
        return c

    @property
    def cells(self) -> list[str]:
        """(layout, level) cells in order: every level of the first layout, then the next."""
        return [cell_key(layout, level) for layout in self.layouts for level in self.levels]

    # ------------------------------------------------------------------ inputs
    def observe_episodes(self, per_episode: Iterable[Mapping]) -> None:
        """Self-play outcomes (tasks.play's per_episode lines), into each cell's window."""
        for e in per_episode:
            if e["cell"] not in self.mix:
                continue
            window = self.windows.setdefault(e["cell"], [])
            window.append(int(bool(e["found"])))
            del window[: -self.cfg.window_episodes]

    def observe_evaluation(self, rows: Iterable[Mapping]) -> None:
        """The latest evaluation's failure per cell replaces the previous one."""
        self.eval_failure = {
            c: v for c, v in eval_failure(rows, self.cfg.eval_failure).items() if c in self.mix
        }

    def path_rates(self) -> dict[str, float]:
        return {c: float(np.mean(w)) for c, w in self.windows.items() if w}

    def failure(self) -> dict[str, float] | None:
        inputs = []
        if "eval" in self.cfg.inputs:
            inputs.append(self.eval_failure)
        if "selfplay" in self.cfg.inputs:
            inputs.append({c: 1.0 - r for c, r in self.path_rates().items()})
        return combined_failure(inputs, self.cells)

    # ------------------------------------------------------------------ the mix
    def update(self, step: int) -> dict[str, float]:
        """Recompute the mix from the current inputs (uniform while disabled); its metrics."""
        failure = self.failure()
        self.mix = compute_mix(
            failure if self.cfg.enabled else None, self.cells, self.cfg.floor, self.cfg.power
        )
        self.assigned = {}
        self.updated_at_step = int(step)
        metrics = {f"curriculum/{c}": v for c, v in self.mix.items()}
        for c, v in (failure or {}).items():
            metrics[f"curriculum/failure/{c}"] = v
        for c, v in self.eval_failure.items():
            metrics[f"curriculum/eval_failure/{c}"] = v
        for c, v in self.path_rates().items():
            metrics[f"curriculum/selfplay_path_rate/{c}"] = v
            metrics[f"curriculum/selfplay_episodes/{c}"] = float(len(self.windows[c]))
        return metrics

    def draw(self, count: int, split: str, split_size: int, rng: np.random.Generator):
        """count specs: each episode's cell the one furthest below its share of the episodes
        drawn since the update (ties: the first), its kind the cell's next in turn, its index
        random in the split."""
        specs = []
        for _ in range(count):
            total = sum(self.assigned.values()) + 1
            cell = max(self.cells, key=lambda c: self.mix[c] * total - self.assigned.get(c, 0))
            self.assigned[cell] = self.assigned.get(cell, 0) + 1
            turn = self.next_kind.get(cell, 0)
            self.next_kind[cell] = turn + 1
            layout, level = cell.split("-", 1)
            kind = self.kinds[turn % len(self.kinds)]
            specs.append(ScenarioSpec(kind, level, split, int(rng.integers(split_size)), layout))
        return specs

    # ------------------------------------------------------------------ resume
    def state(self) -> dict:
        return {
            "mix": dict(self.mix),
            "eval_failure": dict(self.eval_failure),
            "windows": {c: list(w) for c, w in self.windows.items()},
            "assigned": dict(self.assigned),
            "next_kind": dict(self.next_kind),
            "updated_at_step": self.updated_at_step,
        }

    def restore(self, state: Mapping | None) -> None:
        """A checkpoint's state; cells this run does not have are dropped, new ones start empty
        (a mix that no longer covers the cells starts uniform)."""
        if not state:
            return
        cells = set(self.cells)
        mix = {c: float(v) for c, v in state.get("mix", {}).items()}
        if set(mix) == cells:  # the same cells: the mix goes on; else it starts uniform
            self.mix = mix
        self.eval_failure = {
            c: float(v) for c, v in state.get("eval_failure", {}).items() if c in cells
        }
        self.windows = {
            c: [int(x) for x in w][-self.cfg.window_episodes :]
            for c, w in state.get("windows", {}).items()
            if c in cells
        }
        self.assigned = {c: int(v) for c, v in state.get("assigned", {}).items() if c in cells}
        self.next_kind = {c: int(v) for c, v in state.get("next_kind", {}).items() if c in cells}
        self.updated_at_step = int(state.get("updated_at_step", -1))


__all__ = ["Curriculum", "combined_failure", "compute_mix", "eval_failure"]
