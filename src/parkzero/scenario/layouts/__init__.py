"""How the generator lays out a scene. Each layout draws the scene's geometry from the scenario's
random stream; `generator.py` is the public API over all of them (``layout=``).

``aisle`` (the first generator; `generator.py` adds its start, extras, mirroring and rounding):
- `aisle_parallel`: a parallel parking lane along an aisle;
- `aisle_bays`: a row of perpendicular or diagonal bays off an aisle;
- `shapes`, `draft`, `levels`: the geometry, the draft and the level ranges they share.

``lot`` (car parks; `lot` is its assembly and public entry `build_lot`):
- `lot_levels`, `lot_plan`, `lot_parking`, `lot_start`, `lot_shapes`: its level tables, aisle
  network, parked cars and goal, start and extras, and polygons.
"""
