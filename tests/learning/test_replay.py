import os
import warnings

import pyarrow.parquet as pq
import pytest
from learning_helpers import random_samples

from parkzero.learning.replay import (
    SCHEMA_VERSION,
    VERSION_KEY,
    ReplayCursor,
    ReplayError,
    ReplayReader,
    ReplayWriter,
    read_shard,
    to_table,
)
from parkzero.learning.samples import SampleSet


@pytest.fixture
def two_scenes(open_scenario, cluttered_scenario):
    return [open_scenario, cluttered_scenario]


def test_write_read_round_trip_is_equal(tmp_path, two_scenes):
    samples = random_samples(two_scenes, 37, seed=4)
    path = ReplayWriter(tmp_path, "w0").write_shard(samples, extra={"round": 2})
    assert path.name == "shard-w0-00000000.parquet"
    again = read_shard(path)
    assert again.equals(samples)
    assert again.scenarios == samples.scenarios  # the scenarios themselves, not just names
    meta = pq.read_metadata(path).metadata
    assert meta[VERSION_KEY] == str(SCHEMA_VERSION).encode()
    # The window of a one-shard store is that shard.
    assert ReplayReader(tmp_path).read_window(1000).equals(samples)


def test_a_batch_of_episodes_is_one_shard_and_scenarios_are_stored_once(tmp_path, two_scenes):
    parts = [random_samples(two_scenes, 10, seed=s) for s in range(3)]
    path = ReplayWriter(tmp_path, "w0").write_shard(parts)
    again = read_shard(path)
    assert again.equals(SampleSet.concat(parts)) and len(again.scenarios) == 2
    assert pq.read_schema(path).field("scenario_name").type.value_type == "string"


def test_window_holds_the_newest_rows_and_the_cursor_counts_shards(tmp_path, two_scenes):
    writer = ReplayWriter(tmp_path, "w1")
    parts = [random_samples(two_scenes, 10, seed=s) for s in range(3)]
    for p in parts:
        writer.write_shard(p)
    reader = ReplayReader(tmp_path)
    window = reader.read_window(15)
    expected = SampleSet.concat([parts[1].subset(slice(5, None)), parts[2]])
    assert window.equals(expected)
    assert reader.cursor.rows_total == 30 and len(reader.cursor.shards) == 3
    assert reader.new_rows() == 0
    writer.write_shard(random_samples(two_scenes, 4, seed=9))
    assert reader.new_rows() == 4
    # A resumed reader starts from a saved cursor.
    resumed = ReplayReader(tmp_path, cursor=ReplayCursor.from_dict(reader.cursor.to_dict()))
    assert resumed.new_rows() == 4


def test_writer_sequence_continues_after_a_restart(tmp_path, two_scenes):
    ReplayWriter(tmp_path, "w2").write_shard(random_samples(two_scenes, 3))
    ReplayWriter(tmp_path, "w2").write_shard(random_samples(two_scenes, 3))
    names = sorted(os.listdir(tmp_path))
    assert names == ["shard-w2-00000000.parquet", "shard-w2-00000001.parquet"]
    with pytest.raises(ValueError, match="worker_id"):
        ReplayWriter(tmp_path, ".hidden")


def test_a_hidden_temp_file_is_never_read(tmp_path, two_scenes, monkeypatch):
    good = random_samples(two_scenes, 6, seed=1)
    ReplayWriter(tmp_path, "w0").write_shard(good)
    # A complete, valid shard under a hidden or underscore name is not part of the store ...
    hidden = random_samples(two_scenes, 9, seed=2)
    pq.write_table(to_table(hidden), tmp_path / ".tmp-shard-w9-00000000.parquet")
    pq.write_table(to_table(hidden), tmp_path / "_shard-w9-00000001.parquet")
    reader = ReplayReader(tmp_path)
    assert reader.read_window(100).equals(good)
    assert [i.name for i in reader.scan()] == ["shard-w0-00000000.parquet"]

    # ... and a write that dies before its rename leaves nothing a reader could see.
    def boom(*args, **kwargs):
        raise OSError("disk gone")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError):
        ReplayWriter(tmp_path, "w3").write_shard(hidden)
    monkeypatch.undo()
    assert not any(n.startswith(".tmp-shard-w3") for n in os.listdir(tmp_path))
    assert ReplayReader(tmp_path).read_window(100).equals(good)


def _other_version(path, samples):
    table = to_table(samples)
    meta = dict(table.schema.metadata)
    meta[VERSION_KEY] = str(SCHEMA_VERSION + 1).encode()
    pq.write_table(table.replace_schema_metadata(meta), path)


def test_other_schema_version_and_truncated_shards_are_refused_and_skipped(tmp_path, two_scenes):
    good = random_samples(two_scenes, 8, seed=1)
    ReplayWriter(tmp_path, "w0").write_shard(good)
    newer = tmp_path / "shard-w5-00000000.parquet"
    _other_version(newer, random_samples(two_scenes, 5, seed=2))
    with pytest.raises(
        ReplayError, match=f"shard-w5-00000000.parquet: schema version {SCHEMA_VERSION + 1}"
    ):
        read_shard(newer)

    truncated = tmp_path / "shard-w6-00000000.parquet"
    ReplayWriter(tmp_path, "w6").write_shard(random_samples(two_scenes, 5, seed=3))
    data = truncated.read_bytes()
    truncated.write_bytes(data[: len(data) // 2])
    with pytest.raises(ReplayError, match="shard-w6-00000000.parquet"):
        read_shard(truncated)
    garbage = tmp_path / "shard-w7-00000000.parquet"
    garbage.write_bytes(b"not parquet at all")
    with pytest.raises(ReplayError, match="shard-w7"):
        read_shard(garbage)

    reader = ReplayReader(tmp_path)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        window = reader.read_window(100)
        reader.read_window(100)  # warned once per file, not per read
    assert window.equals(good)
    assert sorted(reader.bad_shards) == [newer.name, truncated.name, garbage.name]
    assert len(caught) == 3 and all("skipping shard" in str(w.message) for w in caught)
    assert reader.cursor.rows_total == 8


def test_empty_store_gives_an_empty_window(tmp_path):
    assert len(ReplayReader(tmp_path / "missing").read_window(10)) == 0
