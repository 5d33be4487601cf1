"""What could not be logged while the tracking server was away: one JSON line per call, on disk.

Entries (`op` names the call):
  {"op": "metrics", "step": 12, "timestamp_ms": ..., "metrics": {"learner/loss": 0.9}}
  {"op": "params", "params": {"a.b": "1"}}
  {"op": "tag", "key": "...", "value": "..."}
  {"op": "artifact", "path": "/abs/file", "artifact_path": "figures"}
  {"op": "status", "status": "FINISHED"}
The file lives in the run directory, so a killed driver leaves it behind like its checkpoints;
the next `resume=` logs it to the same run in order and removes what it logged. An artifact is
logged as its file is then (figures and summaries are rewritten in place; both are the newer).
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path


class Backlog:
    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        self.entries: list[dict] = []
        if self.path.exists():
            for line in self.path.read_text(encoding="utf-8").splitlines():
                try:
                    self.entries.append(json.loads(line))
                except json.JSONDecodeError:
                    continue  # a line cut short by a kill; everything before it is whole

    def __len__(self) -> int:
        return len(self.entries)

    def append(self, entry: dict) -> None:
        self.entries.append(entry)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path, "a", encoding="utf-8") as fh:
            fh.write(json.dumps(entry) + "\n")

    def _rewrite(self) -> None:
        if not self.entries:
            self.path.unlink(missing_ok=True)
            return
        tmp = self.path.with_name(f".tmp-{self.path.name}")
        tmp.write_text("".join(json.dumps(e) + "\n" for e in self.entries), encoding="utf-8")
        os.replace(tmp, self.path)

    def drain(self, send: Callable[[list[dict]], None], skip_ops: tuple[str, ...] = ()) -> int:
        """Hand the entries to send() in order, a run of metrics entries at a time; drop each
        batch once sent, so an error (raised on) or a kill leaves only what was not sent.
        Entries whose op is in skip_ops are dropped unsent. Returns the entries sent."""
        sent = 0
        while self.entries:
            head = self.entries[0]
            n = 1
            if head["op"] == "metrics":
                while n < len(self.entries) and self.entries[n]["op"] == "metrics" and n < 50:
                    n += 1
            batch = self.entries[:n]
            if head["op"] not in skip_ops:
                send(batch)
                sent += len(batch)
            del self.entries[:n]
            self._rewrite()
        return sent

    def summary(self) -> dict:
        """What the entries hold: metric values and their step range, params, tags, artifacts,
        and the final status if that is among them."""
        metrics = [e for e in self.entries if e["op"] == "metrics"]
        steps = [int(e["step"]) for e in metrics]
        status = [e["status"] for e in self.entries if e["op"] == "status"]
        return {
            "entries": len(self.entries),
            "metric_values": sum(len(e["metrics"]) for e in metrics),
            "metric_steps": [min(steps), max(steps)] if steps else None,
            "params": sum(len(e["params"]) for e in self.entries if e["op"] == "params"),
            "tags": sorted({e["key"] for e in self.entries if e["op"] == "tag"}),
            "artifacts": [
                os.path.basename(e["path"]) for e in self.entries if e["op"] == "artifact"
            ],
            "status": status[-1] if status else None,
        }
