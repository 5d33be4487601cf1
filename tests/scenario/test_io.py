import copy
import json

import pytest

from parkzero.scenario import ScenarioError, dumps, load, loads, save, scenario_from_dict

GOOD = {
    "format": "parkzero.scenario/1",
    "name": "hand-written-001",
    "vehicle": {
        "wheelbase_m": 2.8,
        "front_overhang_m": 0.96,
        "rear_overhang_m": 0.929,
        "width_m": 1.942,
        "max_steer_rad": 0.75,
    },
    "start": {"x_m": 0.0, "y_m": 0.0, "yaw_rad": 0.0},
    "goal": {"x_m": 8.0, "y_m": -6.0, "yaw_rad": 1.5708},
    "bounds": {"x_min_m": -15.0, "x_max_m": 25.0, "y_min_m": -15.0, "y_max_m": 15.0},
    "obstacles": [
        {"kind": "vehicle", "polygon": [[1.0, 2.0], [5.7, 2.0], [5.7, 4.0], [1.0, 4.0]]},
        {"kind": "curb", "polygon": [[-15, -14], [25, -14], [25, -13.8], [-15, -13.8]]},
        {"kind": "wall", "polygon": [[10, 5], [14, 5], [14, 9], [13, 9], [13, 6], [10, 6]]},
    ],
}


def test_good_document_round_trips_byte_identically(tmp_path):
    scenario = scenario_from_dict(GOOD)
    assert len(scenario.obstacles) == 3
    save(scenario, tmp_path / "s.json")
    again = load(tmp_path / "s.json")
    assert again == scenario
    assert dumps(again) == (tmp_path / "s.json").read_text()


def _with(path, value):
    doc = copy.deepcopy(GOOD)
    node = doc
    for key in path[:-1]:
        node = node[key]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return doc


BAD = [
    (_with(("format",), "parkzero.scenario/9"), "format"),
    (_with(("name",), KeyError), "name: missing"),
    (_with(("start", "x_m"), KeyError), "start.x_m: missing"),
    (_with(("start", "x_m"), "zero"), "start.x_m: must be a number"),
    (_with(("goal", "yaw_rad"), True), "goal.yaw_rad: must be a number"),
    (_with(("bounds", "x_max_m"), float("inf")), "bounds.x_max_m: must be finite"),
    (_with(("start", "y_m"), float("nan")), "start.y_m: must be finite"),
    (_with(("vehicle", "width_m"), -1.0), "vehicle.width_m"),
    (
        _with(("obstacles", 0, "polygon"), [[0, 0], [1, 1]]),
        "obstacles[0].polygon: needs at least 3",
    ),
    (
        _with(("obstacles", 0, "polygon"), [[0, 0], [2, 2], [2, 0], [0, 2]]),
        "obstacles[0].polygon: is not a simple polygon",
    ),
    (_with(("obstacles", 1, "kind"), "lamp"), "obstacles[1].kind: unknown obstacle kind"),
    (_with(("obstacles", 0, "polygon", 1), [1.0]), "obstacles[0].polygon[1]"),
    (_with(("obstacles",), {}), "obstacles: must be a list"),
    (
        _with(("start",), {"x_m": 30.0, "y_m": 0.0, "yaw_rad": 0.0}),
        "start: vehicle footprint leaves",
    ),
    (
        _with(("goal",), {"x_m": 2.0, "y_m": 3.0, "yaw_rad": 0.0}),
        "goal: vehicle footprint collides",
    ),
    (_with(("bounds", "x_min_m"), 30.0), "bounds: min must be below max"),
]


@pytest.mark.parametrize("doc, message", BAD, ids=[m for _, m in BAD])
def test_bad_documents_are_refused_naming_the_field(doc, message):
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(json.loads(json.dumps(doc, allow_nan=True)))
    assert message in str(err.value)
    assert "\n" not in str(err.value)


def test_invalid_json_names_the_position_and_file(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{"format": "parkzero.scenario/1", ')
    with pytest.raises(ScenarioError, match=r"broken.json: document: invalid JSON at line 1"):
        load(path)


def test_missing_file():
    with pytest.raises(ScenarioError, match="file: not found"):
        load("/nonexistent/s.json")


def test_failed_save_leaves_existing_file_intact(tmp_path, monkeypatch):
    scenario = loads(json.dumps(GOOD))
    target = tmp_path / "s.json"
    save(scenario, target)
    before = target.read_bytes()
    import parkzero.scenario.io as io_module

    def boom(*_args, **_kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(io_module.os, "replace", boom)
    with pytest.raises(OSError):
        save(scenario, target)
    assert target.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["s.json"]  # no temporary left behind


def test_meta_layout_is_optional_and_must_be_a_string():
    doc = copy.deepcopy(GOOD)
    doc["meta"] = {"parking_kind": "parallel", "level": "normal", "split": "val", "index": 3,
                   "seed": 0}  # fmt: skip
    old = scenario_from_dict(doc)  # written before layouts existed
    assert old.meta.layout is None and old.meta.index == 3
    assert "layout" not in json.loads(dumps(old))["meta"]
    doc["meta"]["layout"] = "lot"
    new = scenario_from_dict(doc)
    assert new.meta.layout == "lot"
    assert loads(dumps(new)) == new
    assert list(json.loads(dumps(new))["meta"])[-1] == "layout"
    doc["meta"]["layout"] = 7
    with pytest.raises(ScenarioError, match="meta.layout: must be a string"):
        scenario_from_dict(doc)


def test_hand_written_scenario_has_no_meta():
    assert "meta" not in json.loads(dumps(scenario_from_dict(GOOD)))
