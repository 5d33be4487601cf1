"""The ``lot`` layout: car parks with rows of bays, parallel spaces, islands, pillars and dead ends.

Canonical frame (metres, before one of the eight symmetries of the rectangle is applied):

    bounds          [0, X] x [0, Y], X and Y each 25-60 m; a wall (garage) or kerb (surface lot)
                    0.2-0.3 m thick runs along every side inside the bounds
    aisles          1-3 strips along x, 3.5-6.5 m wide, stacked in y. Below the first aisle a
                    row; between two aisles a band of two rows back to back (nothing, a kerb, a
                    wall or a planted median between them; a kerb at least behind parallel
                    spaces); above the last aisle a row or an open paved area (at most 12 m deep,
                    its far edge cluttered). No aisle runs along the perimeter, so the cross
                    aisles run on past the outermost ones and every corner is a T: leaving a
                    narrow aisle at an L-corner takes one exact sweep that today's planners
                    rarely find
    rows            perpendicular bays (5.0-5.5 m deep), diagonal bays (45-60 degrees, leaning
                    with the aisle's one way, 0.35-0.8 m deeper than the car needs) or a lane of
                    parallel spaces (2.3-2.6 m), facing their aisle
    cross aisles    strips along y at the left end (always) and the right end (55 % of lots),
                    joining every aisle; without the right one every aisle is a dead end at the
                    right wall. Garages put pilasters on the walls beside them (concave walls)
    row ends        kerbed islands (1.5-3.0 m) between a cross aisle and the rows, their noses
                    towards the aisles chamfered or rounded (1.0-2.5 m, the turning corner), some
                    notched by a footpath (concave); a band's diagonal rows' triangular ends, its
                    median and its islands merge into one polygon
    necks           in some lots a cross aisle narrows for 1 m or more between two junctions, at
                    least 4.0-4.5 m from either: a narrow corridor the car must come down

Then the scene is transposed and/or mirrored in x and y (each with probability 1/2), so aisles run
along x or y and the bounds stay [0, width] x [0, height].

Goal conventions, as in the aisle layout: a parallel slot is reversed into, the car along the kerb
facing either way; a perpendicular bay is backed into (the car faces its aisle); a diagonal bay is
driven into forwards. The goal is an interior bay or space of a row of the scenario's kind, with a
parked car on each side (in dead-end lots, a third of the goals are among the last bays before
the dead end); its aisle's other row is of a kind that needs no wider aisle (parallel opposite
parallel, diagonal opposite diagonal or parallel, perpendicular opposite anything).

Slack and widths by level (L = 4.689 m vehicle length, W = 1.942 m width; ``lot_level_ranges``):

    parallel slot length   normal L + 1.2 .. 1.6   complex L + 0.8 .. 1.1   extreme L + 0.5 .. 0.7
                           (gap between the bumpers of the two neighbours). Below about L + 1.0
                           half the slack is under 0.5 m and no whole 0.5 m step leaves the slot:
                           the planners' cut motions (planning/motions.py) do
    bay width              normal W + 0.9 .. 1.2   complex W + 0.6 .. 0.9   extreme W + 0.4 .. 0.6
                           (across the bay's axis; every bay row of the lot uses the same band)
    aisle width            the top / middle / bottom third of [A_min, 6.5 m] for normal / complex /
                           extreme, A_min = 3.5 m parallel, 4.1 m perpendicular, 3.5 (45 deg) ..
                           4.0 m (60 deg) diagonal; an aisle takes the A_min of its rows' kinds
    cross aisle width      normal 6.0 .. 6.5, complex 5.5 .. 6.0, extreme 5.0 .. 5.5 m
    neck                   chance 0.3 / 0.45 / 0.6 (where a band is deep enough: about one lot in
                           six), width 4.2-4.5 / 3.9-4.2 / 3.6-3.9 m
    clutter                bays occupied 55 / 75 / 90 %, badly parked 8 / 15 / 25 % of the parked
                           cars away from the goal and the row ends (skewed 4-10 degrees, over a
                           line, standing out 0.15 / 0.3 / 0.4 m into the aisle), 3-6 / 6-10 /
                           10-15 extra obstacles (bins, motorbikes, trolley shelters, L-shapes,
                           barriers, pillars, irregular blobs) in empty bays, at the closed ends of
                           dead ends and along the far edge of an open area

Parked cars are 4.2-5.2 m long and 1.7-2.0 m wide. Garages (40 %) have walls, wall medians and
pillars on the bay lines near the back of the rows; surface lots have kerbs, planted medians and
tree islands in place of a bay.

The start is on drivable space (an aisle, a cross aisle or the open area; its footprint 0.15 m
inside it and 0.25 m clear of every obstacle), its centre 5-45 m from the goal's:
- "entry" (30 / 20 / 10 % of bay scenes, where the aisle has room): the bay's own entry run
  backwards, out of the bay and one arc at 1.0-1.3 x the minimum radius onto the aisle's heading,
  checked free every 0.1 m; from there one Reeds-Shepp word (arc, then straight) reaches the goal;
- "near" (30 / 20 / 10 % of the rest): in the goal's aisle, centres 5-12 m apart;
- "anywhere": an aisle (the goal's a fifth of the time), a cross aisle or the open area, centres
  10-45 m apart.
Near and anywhere starts head along their aisle either way within 15 / 25 / 35 degrees, or (one in
five) at a uniform heading: half of them face away from the slot. From nine in ten starts no
Reeds-Shepp curve reaches the goal without a collision (parked cars, rows between them).

Extra obstacles keep 1 m from the start and 0.5 m from the goal, stay out of the goal's slot and
out of the aisle in front of it, and stand in an aisle only at the closed end of a dead end (within
1.5 m of its wall), where the start is never placed: they never close the way.

Determinism: scenario ``index`` of a split draws only from ``np.random.default_rng([seed,
split_id, kind_id, level_id, index, LOT_STREAM])`` (`cell.Cell.rng`), apart from the aisle
layout's stream; a draw
that fails its checks is redrawn from the same stream. Coordinates are rounded as in the aisle
layout (1e-4 m, 1e-6 rad), so the JSON text is identical on every machine. The extra obstacles are
the last ``num_extra_obstacles`` of the scenario's obstacles.

The modules, in the order a scene is drawn: `levels` (the numbers by level), `plan` (aisles, rows,
cross aisles and the fixed obstacles), `parking` (the goal and the parked cars), `start` (the start
and the extras), `shapes` (the polygons), `build` (symmetry, rounding and the entry `build_lot`).
"""

from parkzero.scenario.layouts.lot.build import LOT_STREAM, LotLayout, build_lot
from parkzero.scenario.layouts.lot.levels import lot_level_ranges

__all__ = ["LOT_STREAM", "LotLayout", "build_lot", "lot_level_ranges"]
