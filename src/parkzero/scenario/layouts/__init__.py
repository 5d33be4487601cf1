"""How the generator lays out a scene. Each layout draws the scene's geometry from the scenario's
random stream; `generator.py` is the public API over all of them (``layout=``), `config.py` the
data set's shape they share, and `cell` the checked coordinates of one scenario, its seed, name
and redraw loop.

``aisle`` (the first generator; `aisle` is its assembly and entry `build_aisle`):
- `aisle_parallel`: a parallel parking lane along an aisle;
- `aisle_bays`: a row of perpendicular or diagonal bays off an aisle;
- `aisle_start`: the start in the aisle and the extra obstacles;
- `shapes`, `draft`, `levels`: the geometry, the draft and the level ranges (`lot` uses them too).

``lot`` (car parks; the package `lot`, entry `build_lot`):
- `lot.levels`, `lot.plan`, `lot.parking`, `lot.start`, `lot.shapes`, `lot.build`: its level
  tables, aisle network, parked cars and goal, start and extras, polygons, and assembly.
"""
