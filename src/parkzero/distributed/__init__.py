"""Distributed actor-learner training on Ray (the only package that imports ray)."""
