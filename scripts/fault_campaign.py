"""Fault campaign: kill one local training again and again, resume it each time, count what survives.

.venv/bin/python scripts/fault_campaign.py --kills 6 --out /tmp/pz-faults            # full size
.venv/bin/python scripts/fault_campaign.py --small --out /tmp/pz-faults-small        # the test's

One run (`parkzero-train`, local Ray on loopback, its own sqlite MLflow store in OUT) is put through:
- **kill -9 of the whole process tree** (driver, Ray's daemons, workers: the process group, then
  every process naming the session's Ray temp dir) at a moment of one of three kinds, each followed
  by `parkzero-train resume=RUN_DIR`:
  - `random`: a uniform delay after the session's first new shard;
  - `shard_write` / `checkpoint_write`: while a shard or a checkpoint is being written. They are
    hit on purpose by a tight poll (1 ms) of the replay or checkpoint directory for the writer's
    `.tmp-` file and a kill of the process group the moment one appears; the kill counts as a hit
    only if that temp file is still there after the kill (the writer died before its rename);
- **a kill of one self-play worker** (SIGKILL of one `ray::SelfPlayWorker` of this run);
- **a corrupted newest checkpoint** (cut to half its size after a kill): the resume must go on from
  the one before and say so;
- **a truncated shard** (cut to half after a kill): the reader must skip it and say so.

After each kill it reports the shards and rows on disk, then, after the next session, whether every
one of them is still there byte for byte (`rows_lost` counts the rows of any that is not; only the
episodes in flight may be lost, and those never reached a shard), how many files do not read
(`unreadable`, must be 0, the two files damaged on purpose aside) and whether the MLflow run stayed
one run. Bounded: `--kills` kills, `--max-minutes` in all, every wait has a timeout; nothing
listens outside loopback (the run's own check). Writes OUT/campaign.json and prints a table.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import json
import os
import random
import re
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import psutil
import pyarrow.parquet as pq

from parkzero.distributed.processes import kill_all, run_processes
from parkzero.learning.checkpoint import CheckpointError, read_checkpoint

BIN = Path(sys.executable).parent
POLL_S = 0.001  # the temp-file poll: a shard or checkpoint write takes milliseconds

# A small training that checkpoints and writes shards often. Its step count, never the clock, ends
# it; the campaign's own deadline bounds the time.
RUN = [
    "train=smoke",
    "train.time_budget_s=36000",
    "train.eval.num_scenarios=2",
    "train.eval.time_limit_s=1.0",
    "train.min_replay_rows=32",
    "train.steps_per_update=2",
    "selfplay.max_expansions=60",
    "display=false",
]


class CampaignError(RuntimeError):
    pass


# ---------------------------------------------------------------------------------------- the store
def _sha1(path: Path) -> str:
    return hashlib.sha1(path.read_bytes()).hexdigest()


@dataclass
class Snapshot:
    """The run directory as the campaign sees it between sessions."""

    shards: dict[str, tuple[str, int]] = field(default_factory=dict)  # name -> (sha1, rows)
    checkpoints: dict[str, int] = field(default_factory=dict)  # name -> learner step
    unreadable: list[str] = field(default_factory=list)
    temp_files: list[str] = field(default_factory=list)

    @property
    def rows(self) -> int:
        return sum(rows for _, rows in self.shards.values())

    @property
    def newest_step(self) -> int | None:
        return max(self.checkpoints.values(), default=None)


def snapshot(run_dir: Path, damaged: set[str]) -> Snapshot:
    """Every visible shard and checkpoint read back (damaged: names broken on purpose)."""
    snap = Snapshot()
    replay, ckpts = run_dir / "replay", run_dir / "checkpoints"
    for directory in (replay, ckpts):
        if directory.is_dir():
            snap.temp_files += [n for n in os.listdir(directory) if n.startswith(".tmp-")]
    for path in sorted(replay.glob("shard-*.parquet")):
        try:
            snap.shards[path.name] = (_sha1(path), pq.read_table(path).num_rows)
        except Exception as err:  # noqa: BLE001 - any failure to read is what is counted
            if path.name not in damaged:
                snap.unreadable.append(f"{path.name}: {type(err).__name__}")
    for path in sorted(ckpts.glob("ckpt-*.pt")):
        try:
            snap.checkpoints[path.name] = int(read_checkpoint(path)["step"])
        except CheckpointError as err:
            if path.name not in damaged:
                snap.unreadable.append(f"{path.name}: {err.problem}")
    for name in ("run.json", "summary.json", "eval_reference.json"):
        path = run_dir / name
        if path.exists():
            try:
                json.loads(path.read_text())
            except ValueError:
                snap.unreadable.append(name)
    return snap


def compare(before: Snapshot, after: Snapshot, damaged: set[str]) -> dict:
    """What of `before`'s shards `after` no longer holds byte for byte."""
    gone = [
        n
        for n, (sha, _) in before.shards.items()
        if n not in damaged and after.shards.get(n, (None, 0))[0] != sha
    ]
    return {
        "shards_lost_or_rewritten": len(gone),
        "rows_lost": sum(before.shards[n][1] for n in gone),
        "new_shards": len(set(after.shards) - set(before.shards)),
        "new_rows": after.rows - before.rows,
    }


# ------------------------------------------------------------------------------------- the sessions
class Session:
    """One `parkzero-train` process tree: started, watched, killed or waited for."""

    def __init__(self, out: Path, index: int, args: list[str]) -> None:
        self.index = index
        self.ray_tmp = tempfile.mkdtemp(prefix="pzfc-", dir="/tmp")  # short: unix socket paths
        self.log_path = out / f"session-{index:02d}.log"
        self.started = time.monotonic()
        self.tree: list[psutil.Process] = []
        with open(self.log_path, "w") as log:
            self.proc = subprocess.Popen(
                [str(BIN / "parkzero-train"), *args, f"cluster.temp_dir={self.ray_tmp}"],
                cwd=out,
                start_new_session=True,  # its own process group: one killpg reaches the tree
                stdout=subprocess.DEVNULL,
                stderr=log,
            )

    @property
    def stderr(self) -> str:
        return self.log_path.read_text(errors="replace")

    def alive(self) -> bool:
        return self.proc.poll() is None

    def remember_tree(self) -> None:
        """List the tree now, so that kill9 can act at once and still reach everything."""
        self.tree = run_processes(self.proc.pid, self.ray_tmp)

    def kill9(self) -> None:
        """kill -9 of the whole tree: the process group at once, then any process of the tree
        outside it (listed beforehand: once its parent is dead a worker is hard to find) and any
        that names the session's temp dir."""
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self.proc.pid, signal.SIGKILL)
        kill_all(self.tree)
        self.proc.wait(timeout=60)
        kill_all(run_processes(None, self.ray_tmp))

    def wait(self, timeout_s: float) -> int:
        try:
            return self.proc.wait(timeout=max(1.0, timeout_s))
        except subprocess.TimeoutExpired:
            self.kill9()
            raise CampaignError(
                f"session {self.index} did not end within {timeout_s:.0f} s"
            ) from None

    def selfplay_workers(self) -> list[psutil.Process]:
        out = []
        for proc in run_processes(self.proc.pid, self.ray_tmp):
            try:
                if "SelfPlayWorker" in " ".join(proc.cmdline()):
                    out.append(proc)
            except psutil.Error:
                continue
        return out


def _wait_until(predicate, deadline: float, what: str, session: Session, poll_s=0.2) -> None:
    while not predicate():
        if not session.alive():
            raise CampaignError(f"session {session.index} ended while waiting for {what}")
        if time.monotonic() > deadline:
            raise CampaignError(f"timed out waiting for {what}")
        time.sleep(poll_s)


def _shard_names(run_dir: Path) -> set[str]:
    try:
        return {n for n in os.listdir(run_dir / "replay") if n.startswith("shard-")}
    except FileNotFoundError:
        return set()


def _poll_for_temp(directory: Path, prefix: str, deadline: float, session: Session) -> str | None:
    """The name of the first `prefix` temp file seen in directory (1 ms poll), or None."""
    while time.monotonic() < deadline and session.alive():
        try:
            for name in os.listdir(directory):
                if name.startswith(prefix):
                    return name
        except FileNotFoundError:
            pass
        time.sleep(POLL_S)
    return None


def kill_at(session: Session, moment: str, run_dir: Path, rng: random.Random, deadline: float):
    """Kill the session's tree at a moment of the given kind; returns (hit, what was seen)."""
    first = _shard_names(run_dir)
    _wait_until(
        lambda: _shard_names(run_dir) - first, deadline, "the session's first shard", session
    )
    session.remember_tree()
    if moment == "random":
        time.sleep(rng.uniform(1.0, 12.0))
        session.remember_tree()
        session.kill9()
        return None, None
    directory, prefix = {
        "shard_write": (run_dir / "replay", ".tmp-shard-"),
        "checkpoint_write": (run_dir / "checkpoints", ".tmp-ckpt-"),
    }[moment]
    seen = _poll_for_temp(directory, prefix, min(deadline, time.monotonic() + 120), session)
    session.kill9()
    return seen is not None and (directory / seen).exists(), seen


def _damage(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


# ------------------------------------------------------------------------------------- the campaign
def plan(kills: int, small: bool) -> list[dict]:
    """The kills in order: moments cycle random, shard write, checkpoint write; the worker kill
    happens in the first session, the damage after the last two kills."""
    if small:
        return [{"moment": "shard_write", "damage": ["checkpoint", "shard"], "kill_worker": True}]
    moments = ["random", "shard_write", "checkpoint_write"]
    steps = [{"moment": moments[i % 3], "damage": [], "kill_worker": i == 0} for i in range(kills)]
    if kills >= 2:
        steps[-2]["damage"] = ["checkpoint"]
        steps[-1]["damage"] = ["shard"]
    else:
        steps[-1]["damage"] = ["checkpoint", "shard"]
    return steps


def run_campaign(out: Path, kills: int, small: bool, seed: int, max_minutes: float) -> dict:
    rng = random.Random(seed)
    out.mkdir(parents=True, exist_ok=True)
    run_dir = out / "run"
    if run_dir.exists():
        raise CampaignError(f"{run_dir} exists; give an empty --out")
    deadline = time.monotonic() + 60 * max_minutes
    # Sessions are killed long before this step; the last one is given an end close ahead.
    steps_after_last = 4 if small else 20
    base = [
        *RUN,
        "train.max_learner_steps=100000",
        f"train.checkpoint_every_steps={2 if small else 5}",
        f"train.eval.every_steps={10 if small else 20}",
        f"tracking.uri=sqlite:///{out / 'mlflow.db'}",
    ]
    damaged: set[str] = set()
    report: dict = {"command": " ".join(sys.argv), "seed": seed}
    records: list[dict] = []
    session = Session(out, 0, [*base, f"run_dir={run_dir}"])
    previous: Snapshot | None = None
    try:
        planned = plan(kills, small)
        for i, step in enumerate(planned):
            record: dict = {"kill": i + 1, "moment": step["moment"]}
            if step["kill_worker"]:
                record["worker_kill"] = kill_one_worker(session, run_dir, deadline)
            if small:  # two checkpoints first, so a corrupted newest one has one to fall back to
                _wait_until(
                    lambda: len(list((run_dir / "checkpoints").glob("ckpt-*.pt"))) >= 2,
                    deadline,
                    "two checkpoints",
                    session,
                )
            hit, seen = kill_at(session, step["moment"], run_dir, rng, deadline)
            record["hit"] = hit  # None for a random moment
            record["temp_file"] = seen
            record["session_age_s"] = round(time.monotonic() - session.started, 1)
            now = snapshot(run_dir, damaged)
            record["at_kill"] = {
                "shards": len(now.shards),
                "rows": now.rows,
                "newest_checkpoint_step": now.newest_step,
                "temp_files_left": len(now.temp_files),
            }
            if previous is not None:
                records[-1]["after_next_session"] = compare(previous, now, damaged)
            record["unreadable"] = list(now.unreadable)
            expect = []
            if "checkpoint" in step["damage"] and len(now.checkpoints) >= 2:
                newest = max(now.checkpoints, key=now.checkpoints.get)
                _damage(run_dir / "checkpoints" / newest)
                damaged.add(newest)
                fallback = sorted(now.checkpoints.values())[-2]
                record["corrupted_checkpoint"] = newest
                expect.append(("checkpoint", newest, fallback))
            if "shard" in step["damage"] and now.shards:
                victim = sorted(now.shards)[-1]
                _damage(run_dir / "replay" / victim)
                damaged.add(victim)
                record["truncated_shard"] = {"name": victim, "rows": now.shards[victim][1]}
                expect.append(("shard", victim, None))
            previous = snapshot(run_dir, damaged)
            resume = [f"resume={run_dir}", "display=false"]
            if i == len(planned) - 1:  # the last session runs to its end
                valid = [v for n, v in previous.checkpoints.items() if n not in damaged]
                resume.append(f"train.max_learner_steps={max(valid, default=0) + steps_after_last}")
            session = Session(out, i + 1, resume)
            records.append(record)
            check_resume(session, expect, record, deadline)
        final_rc = session.wait(deadline - time.monotonic())
        records[-1]["after_next_session"] = compare(previous, snapshot(run_dir, damaged), damaged)
        if final_rc != 0:
            raise CampaignError(f"the last session exited {final_rc}:\n{session.stderr[-2000:]}")
        report["completed"] = True
    except CampaignError as err:
        report["completed"] = False
        report["error"] = str(err)
        if session.alive():
            session.kill9()
    end = snapshot(run_dir, damaged)
    report["kills"] = records
    report["totals"] = totals(records, end, run_dir, out)
    (out / "campaign.json").write_text(json.dumps(report, indent=1) + "\n")
    return report


def kill_one_worker(session: Session, run_dir: Path, deadline: float) -> dict:
    """SIGKILL one self-play worker of this run; the run must go on (Ray restarts it)."""
    _wait_until(lambda: bool(_shard_names(run_dir)), deadline, "a first shard", session)
    _wait_until(lambda: bool(session.selfplay_workers()), deadline, "a worker", session)
    before = {p.pid for p in session.selfplay_workers()}
    victim = session.selfplay_workers()[0]
    victim.send_signal(signal.SIGKILL)
    shards = _shard_names(run_dir)
    # Restarted: a self-play worker with a pid not seen before; going on: shards keep coming.
    _wait_until(
        lambda: {p.pid for p in session.selfplay_workers()} - before,
        deadline,
        "the killed worker's restart",
        session,
    )
    _wait_until(lambda: len(_shard_names(run_dir) - shards) >= 2, deadline, "new shards", session)
    restarted = sorted({p.pid for p in session.selfplay_workers()} - before)
    return {"pid": victim.pid, "restarted_as": restarted, "run_went_on": session.alive()}


def check_resume(session: Session, expect: list, record: dict, deadline: float) -> None:
    """The resumed session gets going, and says what it skipped of what was damaged."""
    _wait_until(
        lambda: "resuming MLflow run" in session.stderr, deadline, "the resume to start", session
    )
    for kind, name, fallback in expect:
        if kind == "checkpoint":
            m = re.search(r"resuming from (ckpt-\d+\.pt) \(step (\d+)\)", session.stderr)
            record["checkpoint_fallback"] = {
                "said": name in session.stderr and m is not None,
                "resumed_at_step": int(m[2]) if m else None,
                "expected_step": fallback,
            }
        else:
            _wait_until(
                lambda n=name: "skipping shard" in session.stderr and n in session.stderr,
                deadline,
                "the reader to report the truncated shard",
                session,
            )
            record["shard_skipped_and_said"] = True


def totals(records: list[dict], end: Snapshot, run_dir: Path, out: Path) -> dict:
    from parkzero.tracking import Tracker

    info = json.loads((run_dir / "run.json").read_text())
    tracker = Tracker(info["mlflow_tracking_uri"], info.get("mlflow_experiment", "parkzero"))
    runs = tracker.client.search_runs([tracker.experiment_id])
    summary = {}
    if (run_dir / "summary.json").exists():
        summary = json.loads((run_dir / "summary.json").read_text())
    return {
        "kills": len(records),
        "kills_survived": sum(1 for r in records if "after_next_session" in r),
        "writes_hit": {
            m: f"{sum(r['hit'] for r in records if r['moment'] == m)}"
            f"/{sum(1 for r in records if r['moment'] == m)}"
            for m in ("shard_write", "checkpoint_write")
        },
        "rows_lost": sum(r.get("after_next_session", {}).get("rows_lost", 0) for r in records),
        "unreadable_files": sorted(
            {u for r in records for u in r["unreadable"]} | set(end.unreadable)
        ),
        "final_shards": len(end.shards),
        "final_rows": end.rows,
        "final_step": summary.get("step"),
        "worker_restarts": summary.get("worker_restarts"),
        "mlflow_runs": len(runs),
        "mlflow_run_id_kept": [r.info.run_id for r in runs] == [info["mlflow_run_id"]],
        "mlflow_status": runs[0].info.status if runs else None,
    }


def table(report: dict) -> str:
    rows = [
        "| kill | moment (session age) | hit | shards / rows at kill | newest ckpt | lost after resume | new rows | unreadable | damage |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in report["kills"]:
        after = r.get("after_next_session", {})
        damage = []
        if "corrupted_checkpoint" in r:
            fb = r.get("checkpoint_fallback", {})
            damage.append(
                f"ckpt {r['corrupted_checkpoint']} -> resumed at {fb.get('resumed_at_step')}"
                f" (said: {fb.get('said')})"
            )
        if "truncated_shard" in r:
            damage.append(
                f"shard cut ({r['truncated_shard']['rows']} rows; skipped and said:"
                f" {r.get('shard_skipped_and_said', False)})"
            )
        if "worker_kill" in r:
            w = r["worker_kill"]
            damage.append(
                f"a worker killed before (pid {w['pid']}, restarted as {w['restarted_as']})"
            )
        rows.append(
            f"| {r['kill']} | {r['moment']} at {r['session_age_s']:.0f} s "
            f"| {'–' if r['hit'] is None else 'yes' if r['hit'] else 'no'} "
            f"| {r['at_kill']['shards']} / {r['at_kill']['rows']} "
            f"| {r['at_kill']['newest_checkpoint_step']} "
            f"| {after.get('rows_lost', '–')} rows ({after.get('shards_lost_or_rewritten', '–')} shards) "
            f"| {after.get('new_rows', '–')} | {len(r['unreadable'])} | {'; '.join(damage)} |"
        )
    t = report["totals"]
    rows.append("")
    rows.append(
        f"kills survived {t['kills_survived']}/{t['kills']}, writes hit {t['writes_hit']}, "
        f"rows lost {t['rows_lost']}, unreadable files {len(t['unreadable_files'])}, "
        f"final step {t['final_step']} with {t['final_shards']} shards / {t['final_rows']} rows, "
        f"worker restarts {t['worker_restarts']}, MLflow runs {t['mlflow_runs']} "
        f"(same id: {t['mlflow_run_id_kept']}, {t['mlflow_status']})"
    )
    if not report.get("completed"):
        rows.append(f"INCOMPLETE: {report.get('error')}")
    return "\n".join(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="an empty directory")
    parser.add_argument("--kills", type=int, default=6, help="kill -9's of the whole tree")
    parser.add_argument("--small", action="store_true", help="one kill of each kind (tests)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-minutes", type=float, default=45.0)
    args = parser.parse_args()
    if not 1 <= args.kills <= 30:
        parser.error("--kills must be 1..30")
    report = run_campaign(args.out.resolve(), args.kills, args.small, args.seed, args.max_minutes)
    print(json.dumps(report["totals"]))
    print(table(report))
    ok = (
        report["completed"]
        and report["totals"]["rows_lost"] == 0
        and not report["totals"]["unreadable_files"]
        and report["totals"]["mlflow_runs"] == 1
    )
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
