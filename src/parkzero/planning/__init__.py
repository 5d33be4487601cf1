"""Planners (Hybrid A*, MCTS), their shared action set, costs and path checks."""
