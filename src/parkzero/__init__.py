"""parkzero: learning-accelerated MCTS path planning for automated parking."""

__version__ = "0.1.0"
