"""The numpy goal connection the compiled core replaced (planning/connection.py's GoalConnector
before core/analytic_expansion.cpp): the tests' oracle, whose shots and costs the core's equal."""

from __future__ import annotations

import math

import numpy as np

from parkzero.planning import reeds_shepp
from parkzero.planning.common import Connector
from parkzero.planning.connection import ROOT_ACTION, GoalConnector, Shot
from parkzero.planning.costs import STEER_CHANGE_EPS_RAD, safety_rate
from parkzero.planning.reeds_shepp import GEAR_EPS_M
from parkzero.vehicle import VehicleParams

_COARSE_STRIDE = 5  # the coarse pass checks every this-many-th pose


class GoalConnectorReference(GoalConnector):
    """The numpy GoalConnector: the facade's arguments (which it validates), its own shots."""

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        vehicle: VehicleParams = kwargs["vehicle"]
        self.radius_m = vehicle.min_turning_radius_m
        self.max_steer = vehicle.max_steer_rad
        self.drive_gear = np.asarray(kwargs["drive_gear"])
        self.steer_rad = np.asarray(kwargs["steer_rad"], dtype=float)
        self.max_words = kwargs["max_words"]
        self.spacing_m = kwargs.get("spacing_m", 0.1)
        self.max_length_m = kwargs.get("max_length_m", math.inf)
        self._steer_of = {"L": self.max_steer, "R": -self.max_steer, "S": 0.0}
        self.words = (
            reeds_shepp.all_words
            if Connector(kwargs["connector"]) == Connector.REEDS_SHEPP
            else reeds_shepp.dubins_all_words
        )

    def base_cost(self, word: reeds_shepp.Word, node_action: int) -> float:
        """C_path of a candidate word without its safety term, the junction with the tree
        included. Runs for every candidate of every tested node, so it walks the word's plain
        tuple rather than an RSPath."""
        w = self.weights
        kinds, lengths, _ = word
        eff = 0.0
        gears: list[int] = []
        steers: list[float] = []
        for kind, ln in zip(kinds, lengths, strict=True):
            if ln > GEAR_EPS_M:
                eff += w.forward_per_m * ln
                gears.append(1)
            elif ln < -GEAR_EPS_M:
                eff += w.reverse_per_m * -ln
                gears.append(-1)
            else:
                continue  # formula noise: no segment
            steers.append(self._steer_of[kind])
        if not gears:
            return math.inf
        if self.forward:
            # node (its arriving motion) -> word -> goal
            if node_action == ROOT_ACTION:
                gears, steers = [0, *gears], [0.0, *steers]
            else:
                gears = [int(self.drive_gear[node_action]), *gears]
                steers = [float(self.steer_rad[node_action]), *steers]
        else:
            # start (straight wheels) -> word -> node -> the motion the car drives out of it
            steers = [0.0, *steers]
            if node_action != ROOT_ACTION:
                gears = [*gears, int(self.drive_gear[node_action])]
                steers = [*steers, float(self.steer_rad[node_action])]
        changes = 0
        for g0, g1 in zip(gears, gears[1:], strict=False):
            if g0 and g1 and g0 != g1:
                changes += 1
        steer = 0.0
        for s0, s1 in zip(steers, steers[1:], strict=False):
            if abs(s1 - s0) > STEER_CHANGE_EPS_RAD:
                steer += abs(s1 - s0)
        return eff + w.gear_change * changes + w.steer_change_per_rad * steer

    def connect(
        self, pose: np.ndarray, node_action: int, target: np.ndarray, budget: float = math.inf
    ) -> Shot | None:
        """Cheapest collision-free word between pose and target (driving order) under budget."""
        return self.connect_many(np.asarray(pose)[None], [node_action], target, budget)[0]

    def connect_many(
        self, poses: np.ndarray, node_actions, target: np.ndarray, budget: float = math.inf
    ) -> list[Shot | None]:
        """`connect` for several nodes [N, 3] at once: every node's candidate words are sampled and
        checked in one round, which costs less than a round per node. Each node's result is the
        one `connect` returns for it alone (a word's verdict depends only on its own poses)."""
        # Per candidate word: its node, the word's start pose, the word, its cost lower bound.
        entries: list[tuple[int, np.ndarray, reeds_shepp.RSPath, float]] = []
        # A word is at least as long as the straight line: from farther than max_length_m no word
        # qualifies, and enumerating them is most of a shot's cost in Python.
        reach = (
            np.hypot(poses[:, 0] - target[0], poses[:, 1] - target[1]) <= self.max_length_m + 1e-6
        )
        for node, (pose, action) in enumerate(zip(poses, node_actions, strict=True)):
            if not reach[node]:
                continue
            start, goal = (pose, target) if self.forward else (target, pose)
            words = [w for w in self.words(start, goal, self.radius_m) if w[2] <= self.max_length_m]
            # Rank the words by their cost without safety, a lower bound of their full cost, and
            # check the best few together: most shots collide, and one round of sampling and
            # checking costs less than trying the cheapest word alone first.
            ranked = sorted((self.base_cost(p, action), i) for i, p in enumerate(words))
            entries += [
                (node, start, reeds_shepp.word_path(words[i], self.radius_m), c)
                for c, i in ranked[: self.max_words]
                if c < budget
            ]
        shots: list[Shot | None] = [None] * len(poses)
        if entries:
            for node, shot in self._check(entries):
                best = shots[node]
                if best is None or shot.cost < best.cost:  # ties: the better-ranked word
                    shots[node] = shot
        return shots

    def _check(self, entries) -> list[tuple[int, Shot]]:
        """Sample the entries' words, check all of them together; (node, shot) of the free ones,
        in entry order."""
        starts = np.array([e[1] for e in entries], dtype=float)
        sampled = reeds_shepp.sample_paths(starts, [e[2] for e in entries], self.spacing_m)
        k_max = max(len(sp.poses) for sp in sampled)
        padded = np.empty((len(sampled), k_max, 3))
        for j, sp in enumerate(sampled):
            n = len(sp.poses)
            padded[j, :n] = sp.poses
            padded[j, n:] = sp.poses[-1]  # the end pose again: changes no verdict
        # Checked as motions: a word stops being looked at once one of its poses hits.
        free = np.flatnonzero(~self.world.motion_collides(padded[:, ::_COARSE_STRIDE]))
        if free.size:
            free = free[~self.world.motion_collides(padded[free])]
        if free.size == 0:
            return []
        clear = self.world.clearance_lower_bound(padded[free, 1:]).reshape(len(free), k_max - 1)
        out = []
        for row, j in enumerate(free.tolist()):
            poses = sampled[j].poses
            step = np.hypot(np.diff(poses[:, 0]), np.diff(poses[:, 1]))
            rate = safety_rate(clear[row, : len(step)], self.weights) * step
            if not self.forward:
                # The word ends at the node, whose pose the tree already charged.
                rate = rate[:-1]
            cost = entries[j][3] + float(rate.sum())
            path = np.column_stack([poses, sampled[j].gears.astype(float)])
            out.append((entries[j][0], Shot(path, cost)))
        return out
