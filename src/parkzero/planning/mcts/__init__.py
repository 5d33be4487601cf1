"""The paper's MCTS planner (Section IV-A): array tree, PUCT selection, Alg. 1 backpropagation."""

from parkzero.planning.mcts.config import MCTSConfig, SearchMode
from parkzero.planning.mcts.evaluators import (
    Evaluation,
    Evaluator,
    NodeBatch,
    UniformEvaluator,
)
from parkzero.planning.mcts.search import Search, plan, run_lockstep
from parkzero.planning.mcts.tree import EXPLORED, ROOT, TRIMMED, UNEXPLORED, Tree

__all__ = [
    "EXPLORED",
    "ROOT",
    "TRIMMED",
    "UNEXPLORED",
    "Evaluation",
    "Evaluator",
    "MCTSConfig",
    "NodeBatch",
    "Search",
    "SearchMode",
    "Tree",
    "UniformEvaluator",
    "plan",
    "run_lockstep",
]
