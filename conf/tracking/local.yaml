# MLflow in sqlite:///runs/mlflow.db, one store for every local run (TrackingConfig's defaults,
# tracking/config.py); tracking.uri=http://HOST:5000 logs to a server instead.
