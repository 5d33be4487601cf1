"""The training driver: owns the learner, the weight version, checkpoints and all MLflow logging.

Loop: keep every worker busy (in flight bounded with ray.wait) with self-play tasks, whose cells the
curriculum draws, and with the calls of an evaluation when one runs; as shards land, train the
learner from the newest replay window, at most `train_ratio` rows trained per row produced; publish
new weights once per version (one ray.put); checkpoint every few steps. Every `eval.every_steps` an
evaluation of MCTS with the weights of that step (against cached Hybrid A* results) is submitted;
its calls share the workers with self-play (`eval.worker_share`) and are collected as they finish,
so the learner goes on training meanwhile. Everything needed to go on is on disk in run_dir, an
evaluation in flight included, so `resume=RUN_DIR` after a crash (even kill -9) loses only work
in flight.
"""

from __future__ import annotations

import logging
import math
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import ray
import torch

from parkzero.distributed import local_ray
from parkzero.distributed.actors import SelfPlayWorker, stop_workers
from parkzero.distributed.curriculum import Curriculum
from parkzero.distributed.evaluation import EvaluationRound, TrainingEvaluation, best_key
from parkzero.distributed.run_dir import RunDir
from parkzero.distributed.setup import TrainingSetup
from parkzero.learning.learner import Learner
from parkzero.learning.net import PolicyValueNet
from parkzero.learning.replay import ReplayReader
from parkzero.learning.resume import load_newest_valid
from parkzero.tracking import Tracker, require_reachable

log = logging.getLogger("parkzero.train")


@dataclass
class Counters:
    """Driver facts saved in every checkpoint's meta, so a resumed run continues its numbers."""

    episodes: int = 0
    episodes_with_path: int = 0
    rows_produced: int = 0
    rows_trained: int = 0
    tasks_done: int = 0
    tasks_failed: int = 0
    worker_restarts: int = 0
    evaluations: int = 0
    eval_calls_resubmitted: int = 0  # evaluation calls whose worker died, sent again
    # What best.pt was chosen by: {"step", "group", "censored_geomean_s", "success_rate"}
    best_eval: dict | None = None
    elapsed_s: float = 0.0
    nodes: list = field(default_factory=list)  # Ray node ids that ran self-play tasks

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, list) else v) for k, v in self.__dict__.items()}

    @staticmethod
    def from_dict(doc: dict | None) -> Counters:
        c = Counters()
        for k, v in (doc or {}).items():
            if hasattr(c, k):
                setattr(c, k, v)
        return c


def _ray_init(setup: TrainingSetup) -> bool:
    """Start or join Ray; returns True if we started it (and so must shut it down)."""
    if ray.is_initialized():
        return False
    if setup.cluster_address:
        ray.init(address=setup.cluster_address, log_to_driver=False)
    else:
        # A local instance: loopback only (checked), no dashboard. Its ports must never face a
        # network; local_ray says why _node_ip_address alone does not do it.
        local_ray.start(num_cpus=setup.num_cpus, temp_dir=setup.temp_dir)
    return True


class Driver:
    def __init__(self, setup: TrainingSetup, run_dir: Path, resume: bool, display=None) -> None:
        self.setup = setup
        self.cfg = setup.train
        self.dirs = RunDir(run_dir)
        self.display = display
        torch.set_num_threads(self.cfg.learner_torch_threads)
        torch.manual_seed(self.cfg.seed)
        ctx = setup.ctx
        self.num_actions = ctx.selfplay_mcts.actions.num_actions
        model = PolicyValueNet(ctx.features.num_channels, self.num_actions, ctx.net)
        device = self.cfg.learner_device
        if device == "auto":
            device = "cuda" if torch.cuda.is_available() else "cpu"
        self.learner = Learner(
            model,
            ctx.features,
            setup.learner,
            device,
            np.random.default_rng(self.cfg.seed),
            actions=ctx.selfplay_mcts.actions,
        )
        self.reader = ReplayReader(self.dirs.replay)
        self.tracker = Tracker(
            setup.tracking_uri,
            setup.experiment,
            setup.artifact_uri,
            backlog=self.dirs.root / "tracking_backlog.jsonl",  # what a server outage missed
        )
        if resume:
            info = self.dirs.read_run_json()
            self.tracker.resume(info["mlflow_run_id"])
            loaded = load_newest_valid(self.learner, self.dirs.checkpoints)  # skips bad ones
            if loaded is not None:
                self.reader.cursor = loaded[1]
            self.counters = Counters.from_dict(self.learner.meta.get("counters"))
            self.tracker.set_tag("parkzero.resumed_at_step", str(self.learner.step))
        else:
            self.dirs.root.mkdir(parents=True, exist_ok=True)
            self.counters = Counters()
            run_id = self.tracker.start(
                self.dirs.root.name, tags={"parkzero.run_dir": str(self.dirs.root)}
            )
            self.tracker.log_params(setup.composed)
            self.dirs.write_run_files(setup.composed, setup.tracking_uri, setup.experiment, run_id)
            self.tracker.log_artifact(self.dirs.config_yaml, "config")
        self.run_id = self.tracker.run_id
        uri = setup.tracking_uri
        ui = f"mlflow ui --backend-store-uri {uri}" if uri.startswith("sqlite") else f"open {uri}"
        print(
            f"parkzero-train: {'resuming' if resume else 'started'} MLflow run {self.run_id} "
            f"in {self.dirs.root}\n  inspect: {ui}",
            file=sys.stderr,
            flush=True,
        )
        self.evaluation = TrainingEvaluation(self.cfg.eval, ctx, self.dirs, self.tracker)
        t = self.cfg
        self.curriculum = Curriculum.of(t.curriculum, t.layouts, t.levels, t.kinds)
        self.curriculum.restore(self.learner.meta.get("curriculum"))
        # An evaluation in flight at the last checkpoint goes on with the weights it began with.
        pending = self.learner.meta.get("evaluation_round") if resume else None
        self.round: EvaluationRound | None = (
            None if pending is None else EvaluationRound.from_state(pending)
        )
        self.round_box: list = []  # the round's weights, one ray.put
        self.version = -1
        self.weights_box: list = []
        self.t_start = time.monotonic() - float(self.counters.elapsed_s)
        if self.round is not None:
            self.round.started_s = time.monotonic()
        self.last_eval: dict = {}
        self.rate_window: list[tuple[float, int]] = []
        # in-flight task ref -> (the worker running it, "play" or "eval", the eval call's index)
        self._inflight: dict = {}
        self._workers: list = []  # the self-play actors, killed by stop_workers()
        self._worker_pids: dict[str, int] = {}  # worker id -> the pid that last reported
        self._died: set[str] = set()  # workers seen dead (a failed call) that have not reported
        self._phase = "training"

    # ------------------------------------------------------------------ files
    def _checkpoint(self) -> Path:
        self.counters.elapsed_s = time.monotonic() - self.t_start
        self.learner.meta["counters"] = self.counters.to_dict()
        self.learner.meta["curriculum"] = self.curriculum.state()
        self.learner.meta["evaluation_round"] = None if self.round is None else self.round.state()
        return self.learner.save_checkpoint(self.dirs.checkpoints)

    # ------------------------------------------------------------------ weights
    def _publish(self) -> None:
        if self.learner.step != self.version:
            self.version = self.learner.step
            self.weights_box = [ray.put(self.learner.export_weights())]

    # ------------------------------------------------------------------ workers
    def _start_workers(self) -> list:
        return [
            SelfPlayWorker.remote(
                f"w{i}",
                str(self.dirs.replay),
                self.setup.ctx,
                self.cfg.worker_torch_threads,
            )
            for i in range(self.cfg.num_workers)
        ]

    def _submit_play(self, worker):
        gen = self.setup.ctx.generator
        n = self.counters.tasks_done + self.counters.tasks_failed + len(self._inflight)
        rng = np.random.default_rng([self.cfg.seed, self.learner.step, n, 17])
        specs = self.curriculum.draw(
            self.cfg.episodes_per_task, "train", gen.split_size("train"), rng
        )
        seed = [self.cfg.seed, int(self.learner.step), int(n)]
        return worker.play.remote(self.version, self.weights_box, specs, seed)

    def _fill(self, play: bool) -> None:
        """Give every free task slot work: the evaluation's calls first, up to its share of the
        slots (all of them for the final evaluation), self-play in the rest if `play`."""
        slots = self.cfg.inflight_per_worker
        total = slots * len(self._workers)
        r = self.round
        if r is not None and not self.round_box:
            same = r.step == self.version and self.weights_box
            self.round_box = self.weights_box if same else [ray.put(r.weights)]
        cap = (
            total
            if (r is None or r.final or not play)
            else max(1, int(self.cfg.eval.worker_share * total))
        )
        for w in self._workers:
            while True:
                load = sum(1 for v in self._inflight.values() if v[0] is w)
                if load >= slots:
                    break
                evaluating = sum(1 for v in self._inflight.values() if v[1] == "eval")
                if r is not None and r.queue and evaluating < cap:
                    i = r.next_call()
                    method, args = self.evaluation.call(i, r.step, self.round_box)
                    self._inflight[getattr(w, method).remote(*args)] = (w, "eval", i)
                elif play:
                    self._inflight[self._submit_play(w)] = (w, "play", None)
                else:
                    break

    def _collect(self, timeout_s: float) -> dict:
        """Take what finished within timeout_s: self-play stats (their metrics returned) and
        evaluation rows (a round that completes is recorded)."""
        if not self._inflight:
            time.sleep(min(timeout_s, 0.1))
            return {}
        refs = list(self._inflight)
        done, rest = ray.wait(refs, num_returns=1, timeout=timeout_s)
        if done and rest:
            more, _ = ray.wait(rest, num_returns=len(rest), timeout=0)
            done += more
        metrics: dict = {}
        for ref in done:
            worker, kind, index = self._inflight.pop(ref)
            if kind == "eval":
                self._collect_eval(ref, worker, index)
            else:
                metrics.update(self._collect_play(ref, worker))
        return metrics

    def _worker_key(self, worker) -> str:
        return next(f"w{i}" for i, w in enumerate(self._workers) if w is worker)

    def _worker_died(self, worker) -> None:
        """A call failed because its worker died: one restart, however many of its calls were in
        flight (each fails the same way)."""
        key = self._worker_key(worker)
        if key not in self._died:
            self._died.add(key)
            self.counters.worker_restarts += 1

    def _worker_reported(self, key: str, pid: int) -> None:
        """A restarted worker reports a new pid: a restart not yet seen as a failed call (the
        worker died idle, or before its first report) is counted here."""
        known = self._worker_pids.get(key)
        self._worker_pids[key] = pid
        if key in self._died:
            self._died.discard(key)
        elif known is not None and known != pid:
            self.counters.worker_restarts += 1

    def _collect_eval(self, ref, worker, index: int) -> None:
        r = self.round
        assert r is not None, "an evaluation call came back with no evaluation running"
        try:
            row = ray.get(ref)
        except ray.exceptions.RayActorError:  # its worker died (Ray restarts it): send it again
            self._worker_died(worker)
            r.retry(index)
            self.counters.eval_calls_resubmitted += 1
            return
        if row["learner_step"] != r.step:  # pragma: no cover - the worker loads what it is given
            raise RuntimeError(
                f"evaluation of step {r.step} got a row of step {row['learner_step']}"
            )
        r.done(index, row)
        if r.complete:
            self._record_round()

    def _collect_play(self, ref, worker) -> dict:
        try:
            stats = ray.get(ref)
        except ray.exceptions.RayActorError:
            # The worker died mid-task; Ray restarts it. Its shard, if any, was never renamed.
            self._worker_died(worker)
            self.counters.tasks_failed += 1
            return {}
        except ray.exceptions.RayTaskError as err:
            self.counters.tasks_failed += 1
            log.warning("self-play task failed: %s", err)
            return {}
        c = self.counters
        c.tasks_done += 1
        self._worker_reported(stats["worker_id"], stats["pid"])
        if stats.get("node_id") and stats["node_id"] not in c.nodes:
            c.nodes.append(stats["node_id"])
        c.episodes += stats["episodes"]
        c.episodes_with_path += stats["episodes_with_path"]
        self.curriculum.observe_episodes(stats["per_episode"])
        return {
            "selfplay/paths_per_episode": stats["paths"] / max(1, stats["episodes"]),
            "selfplay/path_rate": stats["episodes_with_path"] / max(1, stats["episodes"]),
            # episodes taught by the demonstrator: none found, or its path the cheaper one
            "selfplay/demonstrated_rate": stats["demonstrated"] / max(1, stats["episodes"]),
            # ... by the forward (unweighted) demonstrator, where the best path backed down
            "selfplay/forward_demonstrated_rate": stats["forward_demonstrated"]
            / max(1, stats["episodes"]),
            "selfplay/samples_per_task": stats["samples"],
            "selfplay/expansions_per_s": stats["expansions"] / max(1e-9, stats["search_s"]),
            "selfplay/weights_lag": self.learner.step - stats["weights_version"],
        }

    # ------------------------------------------------------------------ evaluation
    def _map(self, workers, calls) -> list:
        """Run (method, args) calls round-robin on the workers, blocking; retry a call whose
        worker died. Only for the baselines' references, once per run."""
        pending = {}
        results: dict[int, object] = {}
        queue = list(enumerate(calls))
        busy: set[int] = set()
        while queue or pending:
            for w in range(len(workers)):
                if w not in busy and queue:
                    i, (method, args) = queue.pop(0)
                    pending[getattr(workers[w], method).remote(*args)] = (i, w, method, args)
                    busy.add(w)
            done, _ = ray.wait(list(pending), num_returns=1, timeout=5.0)
            for ref in done:
                i, w, method, args = pending.pop(ref)
                busy.discard(w)
                try:
                    results[i] = ray.get(ref)
                except ray.exceptions.RayActorError:  # its worker died: sent again
                    self._worker_died(workers[w])
                    queue.insert(0, (i, (method, args)))
            self._refresh()
        return [results[i] for i in range(len(calls))]

    def _load_references(self, workers) -> None:
        self.evaluation.load_references(
            lambda calls: self._map(workers, calls),
            on_compute=lambda: self._status("computing Hybrid A* references"),
        )

    def _start_round(self, final: bool = False) -> None:
        """Submit an evaluation of the weights of this learner step (its calls go out in
        _fill)."""
        self._publish()
        w = self.learner.export_weights()
        self.round = self.evaluation.new_round(self.learner.step, w, time.monotonic(), final)
        self.round_box = self.weights_box  # the version just published is this step's
        self._status(f"evaluating step {self.learner.step}")

    def _record_round(self) -> None:
        """A complete evaluation: metrics at its own step, history, best.pt, the curriculum."""
        r = self.round
        assert r is not None and r.complete
        rows = r.ordered_rows()
        metrics = self.evaluation.metrics(rows)
        facts = {
            "completed_at_step": self.learner.step,
            "wall_s": time.monotonic() - r.started_s,
            "calls_resubmitted": r.resubmitted,
        }
        metrics["eval/learner_steps_during"] = float(self.learner.step - r.step)
        metrics["eval/wall_s"] = facts["wall_s"]
        self.counters.evaluations += 1
        group, geomean, neg_success = best_key(metrics, self.cfg.eval.best_group)
        best = self.counters.best_eval
        if (
            best is None
            or best.get("group") != group
            # a best chosen by an older rule (the median) gives way to the next evaluation
            or (geomean, neg_success)
            < (best.get("censored_geomean_s", math.inf), -best["success_rate"])
        ):
            self.counters.best_eval = {
                "step": r.step,
                "group": group,
                "censored_geomean_s": geomean,
                "success_rate": -neg_success,
            }
            out = self.learner.export_torchscript(
                self.dirs.root / "best.pt", weights=r.weights, step=r.step
            )
            self.tracker.log_artifact(out, "checkpoints")
            self.tracker.set_tag("parkzero.best_step", str(r.step))
        metrics["eval/best_step"] = float(self.counters.best_eval["step"])
        self.tracker.log_metrics(metrics, r.step)
        self.last_eval = {"step": r.step, **metrics}
        self.evaluation.record(r.step, metrics, rows, facts)
        self.round, self.round_box = None, []
        # The curriculum takes the new failures at once, logged at the learner's step.
        self.curriculum.observe_evaluation(rows)
        self.tracker.log_metrics(self.curriculum.update(self.learner.step), self.learner.step)
        self._checkpoint()

    # ------------------------------------------------------------------ display
    def _status(self, text: str) -> None:
        if self.display is not None:
            self.display.update(self.snapshot(text))

    def _refresh(self) -> None:
        self._status(self._phase)

    def samples_per_s(self) -> float:
        now = time.monotonic()
        self.rate_window = [(t, r) for t, r in self.rate_window if now - t < 120]
        if len(self.rate_window) < 2:
            return 0.0
        (t0, r0), (t1, r1) = self.rate_window[0], self.rate_window[-1]
        return (r1 - r0) / max(1e-9, t1 - t0)

    def snapshot(self, phase: str) -> dict:
        r = self.round
        return {
            "phase": phase,
            "run_id": self.run_id,
            "run_dir": str(self.dirs.root),
            "step": self.learner.step,
            "max_steps": self.cfg.max_learner_steps,
            "elapsed_s": time.monotonic() - self.t_start,
            "budget_s": self.cfg.time_budget_s,
            "samples_per_s": self.samples_per_s(),
            **self.counters.to_dict(),
            "last_eval": self.last_eval,
            "evaluating": None
            if r is None
            else {"step": r.step, "done": len(r.rows), "of": r.num_calls},
            "curriculum": dict(self.curriculum.mix),
        }

    def stop_workers(self) -> None:
        stop_workers(self._workers)
        self._workers = []
        self._inflight.clear()

    # ------------------------------------------------------------------ main loop
    def _budget_left(self) -> bool:
        return (
            self.learner.step < self.cfg.max_learner_steps
            and time.monotonic() - self.t_start < self.cfg.time_budget_s
        )

    def _train_if_allowed(self) -> dict | None:
        c = self.counters
        total = self.reader.scan()
        rows_available = sum(i.rows for i in total)
        c.rows_produced = rows_available
        if rows_available < self.cfg.min_replay_rows:
            return None
        batch = self.learner.cfg.batch_size
        allowed = int((self.cfg.train_ratio * rows_available - c.rows_trained) // batch)
        steps = min(
            allowed, self.cfg.steps_per_update, self.cfg.max_learner_steps - self.learner.step
        )
        if steps <= 0:
            return None
        window = self.reader.read_window(self.cfg.window_rows)
        t0 = time.perf_counter()
        losses = self.learner.train_steps(window, steps)
        dt = time.perf_counter() - t0
        c.rows_trained += int(losses.get("steps", 0)) * batch
        losses["learner_samples_per_s"] = losses.get("steps", 0) * batch / max(dt, 1e-9)
        return losses

    def _finish_evaluations(self) -> None:
        """The run's end: no new self-play; an evaluation in flight completes, then one of the
        last step (unless it was just evaluated), each on every worker."""
        self._phase = "final evaluation"
        while True:
            if self.round is None:
                if self.last_eval.get("step") == self.learner.step:
                    return
                self._start_round(final=True)
            assert self.round is not None
            self.round.final = True
            self._fill(play=False)
            self._collect(timeout_s=1.0)
            self._refresh()

    def run(self) -> dict:
        phase_start = self.learner.step
        workers = self._workers = self._start_workers()
        self._load_references(workers)
        self._publish()
        if self.round is not None and self.round.complete:
            self._record_round()  # restored with every row back: the crash came before its record
        if self.round is None and self.counters.evaluations == 0:
            self._start_round()  # step 0: the untrained network, the left end of Fig. 5a
        self.tracker.log_metrics(self.curriculum.update(self.learner.step), self.learner.step)
        every = self.cfg.curriculum.every_steps
        next_mix = (self.learner.step // every + 1) * every
        next_ckpt = (
            self.learner.step // self.cfg.checkpoint_every_steps + 1
        ) * self.cfg.checkpoint_every_steps
        next_eval = (self.learner.step // self.cfg.eval.every_steps + 1) * self.cfg.eval.every_steps
        while self._budget_left():
            self._fill(play=True)
            metrics = self._collect(timeout_s=1.0)
            losses = self._train_if_allowed()
            if losses:
                metrics.update({f"learner/{k}": v for k, v in losses.items()})
                self._publish()
            c = self.counters
            self.rate_window.append((time.monotonic(), c.rows_produced))
            if metrics:
                metrics.update(
                    {
                        "episodes": c.episodes,
                        "replay_rows": c.rows_produced,
                        "rows_trained": c.rows_trained,
                        "samples_per_s": self.samples_per_s(),
                        "worker_restarts": c.worker_restarts,
                        "eval_calls_resubmitted": c.eval_calls_resubmitted,
                    }
                )
                self.tracker.log_metrics(metrics, self.learner.step)
            step = self.learner.step
            if step >= next_mix:
                self.tracker.log_metrics(self.curriculum.update(step), step)
                next_mix = (step // every + 1) * every
            if step >= next_ckpt:
                self._checkpoint()
                next_ckpt = (step // self.cfg.checkpoint_every_steps + 1) * (
                    self.cfg.checkpoint_every_steps
                )
            if step >= next_eval and self.round is None:
                # One evaluation at a time: one that falls due while another runs starts when
                # that one is recorded, at the step the learner has reached by then.
                self._start_round()
                next_eval = (step // self.cfg.eval.every_steps + 1) * self.cfg.eval.every_steps
            self._phase = (
                "training" if self.round is None else f"training, evaluating step {self.round.step}"
            )
            self._refresh()
        # Final: the evaluations, checkpoint, model, summary.
        self._finish_evaluations()
        latest = self._checkpoint()
        self.tracker.log_artifact(latest, "checkpoints")
        model = self.learner.export_torchscript(self.dirs.root / "model.pt")
        self.tracker.log_artifact(model, "checkpoints")
        self.stop_workers()  # their in-flight episodes are lost, as a kill would lose them
        summary = {
            **self.snapshot("finished"),
            "steps_this_session": self.learner.step - phase_start,
            "model": str(model),
            "best_model": str(self.dirs.root / "best.pt"),
            "latest_checkpoint": str(latest),
            "tracking": self.tracker.report(),  # what a tracking server outage left unlogged
        }
        self.tracker.log_artifact(self.dirs.write_summary(summary))
        self.tracker.finish("FINISHED")
        return summary


def train(setup: TrainingSetup, run_dir: Path, resume: bool, display=None) -> dict:
    """Run (or resume) a training; on an error, save what we have and mark the MLflow run FAILED."""
    require_reachable(setup.tracking_uri)  # before Ray starts: a wrong URI fails in seconds
    started_ray = _ray_init(setup)
    driver = None
    try:
        driver = Driver(setup, run_dir, resume, display)
        return driver.run()
    except BaseException as err:
        if driver is not None:
            try:
                driver._checkpoint()
            except Exception:  # pragma: no cover - the last periodic checkpoint still stands
                log.error("could not write a final checkpoint:\n%s", traceback.format_exc())
            status = "KILLED" if isinstance(err, KeyboardInterrupt) else "FAILED"
            driver.tracker.set_tag("parkzero.error", f"{type(err).__name__}: {err}"[:5000])
            driver.tracker.finish(status)
        raise
    finally:
        if driver is not None:
            driver.stop_workers()  # on every way out: no actor keeps working (or holding CPUs)
        if started_ray:
            local_ray.stop()
