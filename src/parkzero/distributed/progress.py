"""A live terminal display of the training: learner step, episodes, samples/s, latest evaluation."""

from __future__ import annotations

import sys
import time

from rich.live import Live
from rich.table import Table


def _fmt(v, spec=".3f"):
    return "–" if v is None else format(v, spec)


def _eval_line(e: dict) -> str:
    """The latest evaluation: the hard tier's (else all) censored median, success, quality."""
    group = "hard" if "eval/hard/mcts_censored_median_s" in e else "all"
    return (
        f"step {e.get('step', '–')} ({group}): MCTS median "
        f"{_fmt(e.get(f'eval/{group}/mcts_censored_median_s'))} s, success "
        f"{_fmt(e.get(f'eval/{group}/mcts_success_rate'), '.2f')}, quality met "
        f"{_fmt(e.get(f'eval/{group}/mcts_quality_rate'), '.2f')}, vs tuned HA* "
        f"{_fmt(e.get(f'eval/{group}/ratio_vs_hybrid_astar_tuned'), '.2f')}"
    )


def _running_line(r: dict | None) -> str:
    return "–" if not r else f"step {r['step']}: {r['done']} of {r['of']} scenarios back"


def _mix_line(mix: dict | None) -> str:
    return "–" if not mix else "  ".join(f"{c} {v:.2f}" for c, v in mix.items())


class LiveDisplay:
    """rich.live on a terminal; one plain line every `plain_every_s` otherwise (logs, CI)."""

    def __init__(self, plain_every_s: float = 15.0, enabled: bool = True) -> None:
        self.enabled = enabled
        self.tty = sys.stdout.isatty()
        self.plain_every_s = plain_every_s
        self._last_plain = 0.0
        self._live = None

    def __enter__(self) -> LiveDisplay:
        if self.enabled and self.tty:
            self._live = Live(
                self._render({"phase": "starting"}), refresh_per_second=2, transient=False
            )
            self._live.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        if self._live is not None:
            self._live.__exit__(*exc)

    def _render(self, s: dict):
        table = Table(
            title=f"parkzero-train  [{s.get('phase', '')}]", show_header=False, expand=False
        )
        table.add_column("what", style="bold")
        table.add_column("value")
        e = s.get("last_eval") or {}
        rows = [
            ("run", f"{s.get('run_id', '')}  {s.get('run_dir', '')}"),
            ("learner step", f"{s.get('step', 0)} / {s.get('max_steps', '?')}"),
            ("elapsed", f"{s.get('elapsed_s', 0):.0f} s of {s.get('budget_s', 0):.0f} s"),
            ("episodes", f"{s.get('episodes', 0)} ({s.get('episodes_with_path', 0)} found a path)"),
            (
                "replay rows",
                f"{s.get('rows_produced', 0)} produced, {s.get('rows_trained', 0)} trained",
            ),
            ("samples/s", f"{s.get('samples_per_s', 0):.1f}"),
            ("workers", f"{s.get('tasks_done', 0)} tasks, {s.get('worker_restarts', 0)} restarts"),
            ("last eval", _eval_line(e)),
            ("evaluating", _running_line(s.get("evaluating"))),
            ("curriculum", _mix_line(s.get("curriculum"))),
        ]
        for k, v in rows:
            table.add_row(k, v)
        return table

    def update(self, snapshot: dict) -> None:
        if not self.enabled:
            return
        if self._live is not None:
            self._live.update(self._render(snapshot))
            return
        now = time.monotonic()
        if now - self._last_plain >= self.plain_every_s or snapshot.get("phase") != "training":
            self._last_plain = now
            e = snapshot.get("last_eval") or {}
            print(
                f"[{snapshot.get('phase')}] step {snapshot.get('step')} episodes {snapshot.get('episodes')} "
                f"rows {snapshot.get('rows_produced')} samples/s {snapshot.get('samples_per_s', 0):.1f} "
                f"eval {_eval_line(e)}",
                flush=True,
            )
