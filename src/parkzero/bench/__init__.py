"""Benchmarks: both planners on the same scenarios, same checker, same cost."""
