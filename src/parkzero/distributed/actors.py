"""Self-play workers as Ray actors: thin shells around `tasks`."""

from __future__ import annotations

import contextlib
import os
import socket

import numpy as np
import ray
import torch

from parkzero.distributed import tasks
from parkzero.learning.net import NetworkEvaluator, PolicyValueNet
from parkzero.learning.replay import ReplayWriter
from parkzero.scenario.sets import ScenarioSpec


@ray.remote(num_cpus=1, max_restarts=-1, max_task_retries=0)
class SelfPlayWorker:
    """Holds a network copy and a world cache; loads weights only when their version changes.

    max_restarts=-1: a killed worker comes back (its __init__ runs again, the replay writer resumes
    its shard numbering); the driver resubmits the task that was in flight.
    """

    def __init__(
        self,
        worker_id: str,
        replay_dir: str,
        ctx: tasks.TaskContext,
        torch_threads: int = 1,
    ):
        torch.set_num_threads(torch_threads)
        self.worker_id = worker_id
        self.ctx = ctx
        self.writer = ReplayWriter(replay_dir, worker_id)
        num_actions = ctx.selfplay_mcts.actions.num_actions
        self.model = PolicyValueNet(ctx.features.num_channels, num_actions, ctx.net)
        self.model.eval()
        self.evaluator = NetworkEvaluator(self.model, ctx.features)
        self.version: int | None = None
        # The evaluation's own copy: an evaluation runs the weights of the step it was submitted
        # at while self-play on the same worker moves on to newer ones; neither reloads for the
        # other.
        self.eval_model = PolicyValueNet(ctx.features.num_channels, num_actions, ctx.net)
        self.eval_model.eval()
        self.eval_version: int | None = None
        self.worlds = tasks.WorldCache(ctx)  # self-play's; an evaluation call builds its own

    @staticmethod
    def _load(model, current: int | None, version: int, weights_box: list) -> int:
        # The ref travels inside a list so Ray does not fetch it unless the version is new.
        if version != current:
            model.load_state_dict(ray.get(weights_box[0]))
            model.eval()
        return version

    def _sync(self, version: int, weights_box: list) -> None:
        fresh = version != self.version
        self.version = self._load(self.model, self.version, version, weights_box)
        if fresh:  # the evaluator runs an export of the weights (learning/export.py): redone
            self.evaluator.load(self.model)

    def identity(self) -> dict:
        return {
            "worker_id": self.worker_id,
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "node_id": ray.get_runtime_context().get_node_id(),
        }

    def play(
        self, version: int, weights_box: list, specs: list[ScenarioSpec], seed: list[int]
    ) -> dict:
        self._sync(version, weights_box)
        rng = np.random.default_rng(seed)
        samples, stats = tasks.play(specs, self.evaluator, self.ctx, self.worlds, rng, version)
        if samples is not None:
            shard = self.writer.write_shard(samples, {"weights_version": version, **stats})
            stats["shard"] = shard.name
        stats.update(self.identity())
        return stats

    def reference(self, spec: ScenarioSpec, baseline: str) -> dict:
        return tasks.reference(spec, self.ctx, baseline)

    def evaluate(
        self,
        version: int,
        weights_box: list,
        spec: ScenarioSpec,
        ref: dict | None,
        epsilon: float,
        keep_path: bool,
    ) -> dict:
        """One evaluation scenario with the weights of learner step `version`, from cold caches
        (tasks.evaluate); the row says the step."""
        self.eval_version = self._load(self.eval_model, self.eval_version, version, weights_box)
        row = tasks.evaluate(
            spec,
            ref,
            lambda: NetworkEvaluator(self.eval_model, self.ctx.features),
            self.ctx,
            epsilon,
            keep_path,
        )
        row["learner_step"] = int(version)
        row["worker_id"] = self.worker_id
        return row


def stop_workers(workers: list) -> None:
    """Kill the self-play actors and so the tasks they run: a run's stop path.

    ray.cancel cannot do it: force=True is refused for actor tasks ("not supported for actor
    tasks"), and without force a running task of a regular actor only gets a flag it would have to
    poll. Killing loses the episodes in flight, as kill -9 would; a shard being written stays a
    .tmp- file, which the next writer with that worker id removes.
    """
    for worker in workers:
        with contextlib.suppress(Exception):  # already dead, or Ray already shut down
            ray.kill(worker, no_restart=True)
