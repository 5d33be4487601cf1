"""Per-kind layouts of the generator: each draws a `Draft` (the slot row, the goal, the aisle and
the far side, in the canonical frame) from the scenario's random stream; `generator.py` adds the
start, the extra obstacles, mirroring and rounding.

- `aisle_parallel`: a parallel parking lane along an aisle;
- `aisle_bays`: a row of perpendicular or diagonal bays off an aisle;
- `shapes`, `draft`, `levels`: the geometry, the draft and the level ranges they share.
"""
