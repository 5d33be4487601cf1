"""Scenario layouts: how the generator lays out a scene (``aisle`` in generator.py, ``lot`` here)."""
