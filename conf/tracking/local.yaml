uri: null              # null: sqlite:///runs/mlflow.db, shared by every local run; or http://HOST:5000
experiment: parkzero
