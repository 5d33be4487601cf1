"""Where runs are tracked (``tracking.*``)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class TrackingConfig:
    # None: sqlite:///runs/mlflow.db, one store shared by every local run; or http://HOST:5000
    uri: str | None = None
    experiment: str = "parkzero"

    def __post_init__(self) -> None:
        if not self.experiment:
            raise ValueError("tracking.experiment must not be empty")
