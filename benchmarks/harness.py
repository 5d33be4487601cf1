"""What every benchmark here shares: its command line, the benchmark's scenarios and settings, the
one timer, and how results are written.

The benchmarks are scripts (`.venv/bin/python benchmarks/NAME.py ...`): Python puts this folder
first on the path, so they import this module as `harness`; tests/benchmarks/conftest.py does the
same. They compose conf/ like the CLIs do, through parkzero.composition.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections import defaultdict
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

from parkzero.cli.config import compose_plain
from parkzero.composition.jobs import BenchJob, bench_job
from parkzero.composition.scenarios import ALL_KINDS, ScenarioSet
from parkzero.scenario import Level, SceneLayout
from parkzero.scenario.sets import ScenarioSpec

BENCH_OVERRIDES = "overrides of conf/bench.yaml"


# ---------------------------------------------------------------------------- the command line
def parser(doc: str | None, overrides: str | None = None) -> argparse.ArgumentParser:
    """An argument parser described by the first line of the benchmark's docstring; overrides:
    the help of a trailing list of Hydra overrides (None: the benchmark takes none)."""
    out = argparse.ArgumentParser(description=(doc or "").strip().splitlines()[0])
    if overrides is not None:
        out.add_argument("overrides", nargs="*", help=overrides)
    return out


def check_choices(
    parser: argparse.ArgumentParser, name: str, values: Iterable[str], known: Iterable[str]
) -> None:
    """parser.error naming the option and the known values when values has an unknown one."""
    known = list(known)
    bad = [v for v in values if v not in known]
    if bad:
        parser.error(f"--{name}: unknown {bad}; known: {known}")


# ---------------------------------------------------------------------------- scenarios, settings
def job(overrides: Sequence[str]) -> BenchJob:
    """The benchmark's job (conf/bench.yaml with overrides): planner settings, scenarios, model."""
    return bench_job(compose_plain("bench", list(overrides)))


def cell_specs(job: BenchJob, layout: str, level: str, n: int) -> list[ScenarioSpec]:
    """The first n scenarios of one layout x level cell of the job's split, kinds round-robin
    (the benchmark's order)."""
    scenarios = ScenarioSet(
        ALL_KINDS, (Level(level),), job.options.split, n, 0, (SceneLayout(layout),)
    )
    return scenarios.specs()


# ---------------------------------------------------------------------------- the timer
def timed(fn: Callable[[], Any], clock: Callable[[], float] = time.perf_counter):
    """(seconds, result) of one call of fn."""
    t0 = clock()
    result = fn()
    return clock() - t0, result


def time_calls(
    fn: Callable[[], Any],
    repeats: int,
    warmup: int = 1,
    clock: Callable[[], float] = time.perf_counter,
) -> list[float]:
    """Seconds of each of repeats calls of fn, after warmup untimed ones (first calls fill caches
    and let torch's profiling executor settle). Callers take the statistic they report."""
    if repeats < 1 or warmup < 0:
        raise ValueError(f"repeats must be >= 1 and warmup >= 0, got {repeats}, {warmup}")
    for _ in range(warmup):
        fn()
    return [timed(fn, clock)[0] for _ in range(repeats)]


# (label, owner, attribute, top-level): what PhaseTimer wraps.
Phase = tuple[str, object, str, bool]


class PhaseTimer:
    """Seconds per phase while active: each phase's function (a class's method or a module's
    function) is wrapped on entry and restored on exit, a context manager.

    A top-level phase counts only the calls made while no other timed phase runs, so top-level
    phases do not overlap and what none of them covers is the rest; a phase that is not top-level
    counts every call, whoever the caller, and breaks another down. The wrappers add about a
    microsecond per call.
    """

    def __init__(self, phases: Sequence[Phase], clock: Callable[[], float] = time.perf_counter):
        self.phases = list(phases)
        self.clock = clock
        self.seconds: dict[str, float] = defaultdict(float)
        self.calls: dict[str, int] = defaultdict(int)
        self._active = 0
        self._saved: list[tuple[object, str, object]] = []

    def __enter__(self) -> PhaseTimer:
        for label, owner, name, top in self.phases:
            inner = vars(owner).get(name)  # the plain function, not a bound or inherited one
            if not callable(inner):
                self.__exit__()
                raise ValueError(f"phase {label!r}: {owner!r} defines no function {name!r}")
            self._saved.append((owner, name, inner))
            setattr(owner, name, self._wrap(label, inner, top))
        return self

    def __exit__(self, *exc) -> None:
        for owner, name, inner in reversed(self._saved):
            setattr(owner, name, inner)
        self._saved.clear()

    def _wrap(self, label: str, inner, top: bool):
        def wrapper(*args, **kwargs):
            counted = not top or self._active == 0
            self._active += 1
            t0 = self.clock()
            try:
                return inner(*args, **kwargs)
            finally:
                self._active -= 1
                if counted:
                    self.seconds[label] += self.clock() - t0
                    self.calls[label] += 1

        return wrapper


def median(values: Sequence[float]) -> float | None:
    """The median, None for no values."""
    return float(statistics.median(values)) if len(values) else None


# ---------------------------------------------------------------------------- output
def markdown_table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A GitHub table of rows under header, every cell as its str()."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows]
    return "\n".join(lines)


def write_results(out_dir: str | Path, name: str, doc: dict, text: str) -> Path:
    """OUT_DIR/NAME.json (doc: the settings and every measurement) and OUT_DIR/NAME.md (text:
    the tables), then the tables on stdout; returns OUT_DIR."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{name}.json").write_text(json.dumps(doc, indent=1) + "\n")
    text = text.rstrip("\n") + "\n"
    (out / f"{name}.md").write_text(text)
    print(text, end="")
    return out
