"""The replay store: parquet shards in one directory, written atomically, read as a sliding window.

Layout: ``ROOT/shard-{worker}-{seq:08d}.parquet``, one shard per batch of episodes of one worker.
A shard is written to ``ROOT/.tmp-shard-...`` (a name parquet dataset discovery and this reader
skip), flushed to disk, then ``os.replace``d to its final name, so a reader sees a whole shard or
none. Shards are never modified after that.

Rows hold the compact node state and labels (``SampleSet``), not feature planes: the learner
re-renders features with its cached static layers (a minibatch of 256 rows in about 15 ms on one
CPU core, docs/components.md). Measured
with ``benchmarks/bench_net.py --replay-bytes`` on 1131 real tree nodes (zstd): 47.5 B/row for a
whole shard (26 B/row marginal) against 246 B/row for the 9 binary planes bit-packed at 64 x 64 (113 B/row at
32 x 32) -- 5-10x smaller, and a change of the features needs no new data.
Each shard's scenarios are stored once, as zlib'd JSON in the parquet schema metadata
(``parkzero.replay.scenarios``); rows name theirs in a dictionary-encoded ``scenario_name`` column.
The schema's version is ``parkzero.replay.schema_version``; writer and reader share ``SCHEMA``.
"""

from __future__ import annotations

import base64
import json
import os
import re
import warnings
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from parkzero.atomic import atomic_write
from parkzero.errors import UnusableFileError
from parkzero.learning.samples import SampleSet
from parkzero.scenario import ScenarioError, loads

SCHEMA_VERSION = 1
VERSION_KEY = b"parkzero.replay.schema_version"
SCENARIOS_KEY = b"parkzero.replay.scenarios"
NUM_ACTIONS_KEY = b"parkzero.replay.num_actions"
EXTRA_KEY = b"parkzero.replay.extra"
COMPRESSION = "zstd"

_SHARD_RE = re.compile(r"^shard-(?P<worker>[A-Za-z0-9][A-Za-z0-9_.-]*)-(?P<seq>\d{8,})\.parquet$")
_WORKER_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


class ReplayError(UnusableFileError):
    """A shard that cannot be used: wrong schema version, not parquet, truncated; names the file."""


def schema(num_actions: int) -> pa.Schema:
    """The shard schema (without metadata) for an action space of num_actions."""
    a = int(num_actions)
    return pa.schema(
        [
            ("scenario_name", pa.dictionary(pa.int32(), pa.string())),
            ("pose", pa.list_(pa.float32(), 3)),
            ("parent_pose", pa.list_(pa.float32(), 3)),
            ("target_pose", pa.list_(pa.float32(), 3)),
            ("gear", pa.int8()),
            ("steer_rad", pa.float32()),
            ("parent_gear", pa.int8()),
            ("parent_steer_rad", pa.float32()),
            ("visit_counts", pa.list_(pa.int32(), a)),
            ("policy", pa.list_(pa.float32(), a)),
            ("value", pa.float32()),
            ("weights_version", pa.int32()),
        ]
    )


def _fixed_list(values: np.ndarray, dtype: pa.DataType) -> pa.FixedSizeListArray:
    v = np.ascontiguousarray(values)
    return pa.FixedSizeListArray.from_arrays(pa.array(v.reshape(-1), type=dtype), v.shape[1])


def to_table(samples: SampleSet, extra: dict | None = None) -> pa.Table:
    """The samples as one shard's table, scenarios and the schema version in its metadata."""
    names = np.array([sc.name for sc in samples.scenarios] or [""], dtype=object)
    scenario_name = pa.DictionaryArray.from_arrays(
        pa.array(samples.scene_index.astype(np.int32)), pa.array(list(names), pa.string())
    )
    columns = [
        scenario_name,
        _fixed_list(samples.pose.astype(np.float32), pa.float32()),
        _fixed_list(samples.parent_pose.astype(np.float32), pa.float32()),
        _fixed_list(samples.target_pose.astype(np.float32), pa.float32()),
        pa.array(samples.gear.astype(np.int8)),
        pa.array(samples.steer_rad.astype(np.float32)),
        pa.array(samples.parent_gear.astype(np.int8)),
        pa.array(samples.parent_steer_rad.astype(np.float32)),
        _fixed_list(samples.visit_counts.astype(np.int32), pa.int32()),
        _fixed_list(samples.policy.astype(np.float32), pa.float32()),
        pa.array(samples.value.astype(np.float32)),
        pa.array(samples.weights_version.astype(np.int32)),
    ]
    metadata = {
        VERSION_KEY: str(SCHEMA_VERSION).encode(),
        SCENARIOS_KEY: encode_scenarios(samples.scenario_json()),
        NUM_ACTIONS_KEY: str(samples.num_actions).encode(),
        EXTRA_KEY: json.dumps(extra or {}).encode(),
    }
    return pa.Table.from_arrays(columns, schema=schema(samples.num_actions).with_metadata(metadata))


def encode_scenarios(docs: list[str]) -> bytes:
    """Scenario JSON texts -> the metadata value: base64 of zlib'd JSON (pyarrow repeats the schema
    metadata inside ARROW:schema, so the text is stored twice; compressed it is ~6x smaller)."""
    return base64.b64encode(zlib.compress(json.dumps(docs).encode(), 9))


def decode_scenarios(raw: bytes) -> list[str]:
    return json.loads(zlib.decompress(base64.b64decode(raw, validate=True)))


def _numpy_list(column: pa.ChunkedArray, width: int, dtype) -> np.ndarray:
    flat = column.combine_chunks().flatten().to_numpy(zero_copy_only=False)
    return np.asarray(flat, dtype=dtype).reshape(-1, width)


def check_metadata(path: str | os.PathLike, metadata: dict | None) -> int:
    """The shard's num_actions; ReplayError if its schema version is not SCHEMA_VERSION."""
    metadata = metadata or {}
    raw = metadata.get(VERSION_KEY)
    if raw is None:
        raise ReplayError(path, f"no {VERSION_KEY.decode()} in the parquet metadata: not a shard")
    if raw != str(SCHEMA_VERSION).encode():
        raise ReplayError(
            path,
            f"schema version {raw.decode(errors='replace')}, this reader reads {SCHEMA_VERSION}",
        )
    try:
        return int(metadata[NUM_ACTIONS_KEY])
    except (KeyError, ValueError):
        raise ReplayError(path, f"bad or missing {NUM_ACTIONS_KEY.decode()}") from None


def from_table(table: pa.Table, path: str | os.PathLike = "<table>") -> SampleSet:
    """A shard's table back to a SampleSet (ReplayError on anything unexpected)."""
    num_actions = check_metadata(path, table.schema.metadata)
    expected = schema(num_actions)
    if not table.schema.remove_metadata().equals(expected):
        raise ReplayError(
            path, f"columns {table.schema.names} do not match schema v{SCHEMA_VERSION}"
        )
    try:
        docs = decode_scenarios(table.schema.metadata[SCENARIOS_KEY])
        scenarios = tuple(loads(doc) for doc in docs)
    except (KeyError, ValueError, TypeError, zlib.error, ScenarioError) as err:
        raise ReplayError(path, f"bad scenarios in the metadata: {err}") from None
    by_name = {sc.name: i for i, sc in enumerate(scenarios)}
    names = table.column("scenario_name").combine_chunks()
    if len(table):
        dictionary = names.dictionary.to_pylist()
        try:
            remap = np.array([by_name[n] for n in dictionary], dtype=np.int32)
        except KeyError as err:
            raise ReplayError(
                path, f"row names scenario {err} that the shard does not hold"
            ) from None
        scene_index = remap[names.indices.to_numpy(zero_copy_only=False)]
    else:
        scene_index = np.zeros(0, np.int32)
    col = table.column
    return SampleSet(
        scenarios=scenarios,
        scene_index=scene_index.astype(np.int32),
        pose=_numpy_list(col("pose"), 3, np.float32),
        parent_pose=_numpy_list(col("parent_pose"), 3, np.float32),
        target_pose=_numpy_list(col("target_pose"), 3, np.float32),
        gear=col("gear").to_numpy().astype(np.int8),
        steer_rad=col("steer_rad").to_numpy().astype(np.float32),
        parent_gear=col("parent_gear").to_numpy().astype(np.int8),
        parent_steer_rad=col("parent_steer_rad").to_numpy().astype(np.float32),
        visit_counts=_numpy_list(col("visit_counts"), num_actions, np.int32),
        policy=_numpy_list(col("policy"), num_actions, np.float32),
        value=col("value").to_numpy().astype(np.float32),
        weights_version=col("weights_version").to_numpy().astype(np.int32),
    )


def read_shard(path: str | os.PathLike) -> SampleSet:
    """One shard; ReplayError naming the file if it is of another schema version or unreadable."""
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException) as err:
        raise ReplayError(path, f"not a readable parquet file ({err})") from None
    return from_table(table, path)


class ReplayWriter:
    """Writes one worker's shards; sequence numbers continue after the worker's existing shards."""

    def __init__(self, root: str | os.PathLike, worker_id: str) -> None:
        if not isinstance(worker_id, str) or not _WORKER_RE.match(worker_id):
            raise ValueError(
                f"replay.worker_id must match {_WORKER_RE.pattern} (letters, digits, _ . -), "
                f"got {worker_id!r}"
            )
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        self.worker_id = worker_id
        seqs = [
            int(m["seq"])
            for m in map(_SHARD_RE.match, os.listdir(self.root))
            if m and m["worker"] == worker_id
        ]
        self.next_seq = max(seqs, default=-1) + 1
        # A crashed writer of this worker may have left temp files; they are garbage.
        for name in os.listdir(self.root):
            if name.startswith(f".tmp-shard-{worker_id}-"):
                (self.root / name).unlink(missing_ok=True)

    def shard_name(self, seq: int) -> str:
        return f"shard-{self.worker_id}-{seq:08d}.parquet"

    def write_shard(
        self, samples: SampleSet | Sequence[SampleSet], extra: dict | None = None
    ) -> Path:
        """Write one shard of the samples (one set, or the sets of a batch of episodes); its path.

        extra: small JSON-able facts stored in the metadata (weights version, episode stats).
        """
        if not isinstance(samples, SampleSet):
            samples = SampleSet.concat(samples)
        table = to_table(samples, extra)
        final = self.root / self.shard_name(self.next_seq)
        atomic_write(final, lambda fh: pq.write_table(table, fh, compression=COMPRESSION))
        self.next_seq += 1
        return final


@dataclass(frozen=True, slots=True)
class ShardInfo:
    name: str
    rows: int
    mtime_ns: int
    worker: str
    seq: int


@dataclass(frozen=True, slots=True)
class ReplayCursor:
    """What a learner has seen of the store: every valid shard's name and their rows in all."""

    rows_total: int = 0
    shards: tuple[str, ...] = ()

    def to_dict(self) -> dict:
        return {"rows_total": int(self.rows_total), "shards": list(self.shards)}

    @staticmethod
    def from_dict(doc: dict | None) -> ReplayCursor:
        if not doc:
            return ReplayCursor()
        return ReplayCursor(int(doc["rows_total"]), tuple(str(s) for s in doc["shards"]))


@dataclass
class ReplayReader:
    """Lists shards and reads the newest rows; bad shards are warned about once and skipped."""

    root: str | os.PathLike
    cursor: ReplayCursor = field(default_factory=ReplayCursor)
    cache_shards: int = 256  # decoded shards kept in memory between windows

    def __post_init__(self) -> None:
        self.root = Path(self.root)
        self._info: dict[str, ShardInfo] = {}
        self._bad: dict[str, str] = {}
        self._loaded: dict[str, SampleSet] = {}

    @property
    def bad_shards(self) -> dict[str, str]:
        """Shard name -> why it was skipped."""
        return dict(self._bad)

    def _skip(self, name: str, err: ReplayError) -> None:
        if name not in self._bad:
            warnings.warn(f"replay: skipping shard {err}", RuntimeWarning, stacklevel=3)
        self._bad[name] = err.problem
        self._loaded.pop(name, None)
        self._info.pop(name, None)

    def scan(self) -> list[ShardInfo]:
        """Valid shards, oldest first (by modification time, then name); reads footers only once."""
        try:
            names = os.listdir(self.root)
        except FileNotFoundError:
            return []
        out = []
        for name in names:
            if name.startswith((".", "_")) or name in self._bad:
                continue
            m = _SHARD_RE.match(name)
            if not m:
                continue
            info = self._info.get(name)
            if info is None:
                path = self.root / name
                try:
                    meta = pq.read_metadata(path)
                    check_metadata(path, meta.metadata)
                    mtime = path.stat().st_mtime_ns
                except FileNotFoundError:
                    continue
                except ReplayError as err:
                    self._skip(name, err)
                    continue
                except (OSError, pa.ArrowException) as err:
                    self._skip(name, ReplayError(path, f"not a readable parquet file ({err})"))
                    continue
                info = ShardInfo(name, meta.num_rows, mtime, m["worker"], int(m["seq"]))
                self._info[name] = info
            out.append(info)
        out.sort(key=lambda i: (i.mtime_ns, i.name))
        return out

    def new_rows(self, cursor: ReplayCursor | None = None) -> int:
        """Rows in valid shards that `cursor` (default: this reader's) has not seen."""
        seen = set((cursor or self.cursor).shards)
        return sum(i.rows for i in self.scan() if i.name not in seen)

    def _load(self, info: ShardInfo) -> SampleSet | None:
        hit = self._loaded.get(info.name)
        if hit is not None:
            return hit
        try:
            samples = read_shard(self.root / info.name)
        except ReplayError as err:
            self._skip(info.name, err)
            return None
        self._loaded[info.name] = samples
        return samples

    def read_window(self, max_rows: int) -> SampleSet:
        """The newest max_rows rows (fewer if the store holds fewer), oldest first.

        Updates the cursor to every valid shard present now. A shard that fails to decode is
        skipped with a warning, never raised.
        """
        if max_rows < 1:
            raise ValueError(f"replay.max_rows must be >= 1, got {max_rows!r}")
        infos = self.scan()
        parts: list[SampleSet] = []
        rows = 0
        for info in reversed(infos):
            if rows >= max_rows:
                break
            samples = self._load(info)
            if samples is None:
                continue
            parts.append(samples)
            rows += len(samples)
        valid = [i for i in infos if i.name not in self._bad]
        self.cursor = ReplayCursor(sum(i.rows for i in valid), tuple(i.name for i in valid))
        if len(self._loaded) > self.cache_shards:  # keep what this window used
            keep = {id(p) for p in parts}
            self._loaded = {n: s for n, s in self._loaded.items() if id(s) in keep}
        if not parts:
            return SampleSet.empty(0)
        window = SampleSet.concat(parts[::-1])
        if len(window) > max_rows:
            window = window.subset(slice(len(window) - max_rows, None))
        return window


__all__ = [
    "SCHEMA_VERSION",
    "ReplayCursor",
    "ReplayError",
    "ReplayReader",
    "ReplayWriter",
    "ShardInfo",
    "from_table",
    "read_shard",
    "schema",
    "to_table",
]
