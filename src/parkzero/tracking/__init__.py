"""MLflow tracking (the only package that imports mlflow)."""

from parkzero.tracking.config import TrackingConfig
from parkzero.tracking.mlflow_run import Tracker, flatten, local_store

__all__ = ["Tracker", "TrackingConfig", "flatten", "local_store"]
