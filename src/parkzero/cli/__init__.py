"""Hydra entry points: generate, plan, bench, train (the only package that imports hydra)."""
