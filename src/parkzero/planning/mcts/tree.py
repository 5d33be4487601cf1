"""The search tree: preallocated arrays indexed by node id (after mctx's tree.py), in the compiled
core (core/mcts_tree.hpp), with the core's selection, backup and trimming as its methods.

Node arrays [N]: pose, gear (+1/-1, 0 at the root), steer_rad, cost (C_path from the root),
parent, action (from the parent), driven, status, visits N(n), value V(n) (Alg. 1), connected,
in_flight (selected, awaiting a batched evaluation). Edge arrays [N, A]: children, prior P(n, a),
edge_visits N(n, a), q Q(n, a), virtual_visits. Each is a writable numpy view of the core's storage
at the current capacity; add_nodes may grow it (by doubling), so take a fresh view after that.
"""

from __future__ import annotations

from parkzero import _core

ROOT: int = _core.MCTS_ROOT
NO_CHILD: int = _core.MCTS_NO_CHILD  # the action's child is not created yet (parent UNEXPLORED)
TRIMMED_CHILD: int = _core.MCTS_TRIMMED_CHILD  # trimmed (collision, bounds, repeated cell) or died

UNEXPLORED: int = _core.MCTS_UNEXPLORED
EXPLORED: int = _core.MCTS_EXPLORED
TRIMMED: int = _core.MCTS_TRIMMED

Tree = _core.MctsTree

__all__ = ["EXPLORED", "NO_CHILD", "ROOT", "TRIMMED", "TRIMMED_CHILD", "UNEXPLORED", "Tree"]
