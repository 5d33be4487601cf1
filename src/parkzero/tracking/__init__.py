"""MLflow tracking (the only package that imports mlflow)."""

from parkzero.tracking.config import TrackingConfig
from parkzero.tracking.mlflow_run import Tracker, flatten, local_store
from parkzero.tracking.server import TrackingError, require_reachable

__all__ = [
    "Tracker",
    "TrackingConfig",
    "TrackingError",
    "flatten",
    "local_store",
    "require_reachable",
]
