# A Ray cluster (head + scalable workers) with an MLflow server on PostgreSQL.
#   docker compose -f docker/compose.yaml up -d --scale ray-worker=3
#   docker compose -f docker/compose.yaml exec ray-head parkzero-train cluster.address=auto \
#       tracking.uri=http://mlflow:5000 run_dir=/data/runs/first
#
# WARNING: Ray has no authentication. Anyone who can reach its ports can run code on every node.
# Every published port below is bound to 127.0.0.1; keep it that way, and reach a remote cluster
# through an SSH tunnel or a VPN, never through a port open to an untrusted network.
name: parkzero

x-parkzero: &parkzero
  image: parkzero:cpu
  build: {context: .., dockerfile: docker/Dockerfile.cpu}
  shm_size: 2gb            # Ray's object store lives in /dev/shm
  volumes:
    - runs:/data/runs      # replay shards and checkpoints: every node must see the same run_dir
  environment:
    MLFLOW_TRACKING_URI: http://mlflow:5000
  networks: [parkzero]

services:
  postgres:
    image: postgres:16
    environment:
      POSTGRES_USER: mlflow
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:-mlflow-change-me}
      POSTGRES_DB: mlflow
    volumes: [pgdata:/var/lib/postgresql/data]
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U mlflow -d mlflow"]
      interval: 5s
      retries: 20
    networks: [parkzero]

  mlflow:
    image: parkzero:mlflow
    build: {context: .., dockerfile: docker/Dockerfile.mlflow}
    depends_on:
      postgres: {condition: service_healthy}
    command: >
      mlflow server --host 0.0.0.0 --port 5000
      --backend-store-uri postgresql://mlflow:${POSTGRES_PASSWORD:-mlflow-change-me}@postgres:5432/mlflow
      --artifacts-destination /mlartifacts --serve-artifacts
    volumes: [mlartifacts:/mlartifacts]
    ports: ["127.0.0.1:5000:5000"]
    networks: [parkzero]

  ray-head:
    <<: *parkzero
    command: >
      ray start --head --block --port=6379 --dashboard-host=0.0.0.0 --num-cpus=${HEAD_CPUS:-1}
      --disable-usage-stats
    ports:
      - "127.0.0.1:8265:8265"   # dashboard / `ray job submit --address http://127.0.0.1:8265`
      - "127.0.0.1:10001:10001" # Ray client (ray://127.0.0.1:10001)

  ray-worker:
    <<: *parkzero
    depends_on: [ray-head]
    command: ray start --block --address=ray-head:6379 --disable-usage-stats
    deploy:
      replicas: 2

  # A GPU learner node: `docker compose --profile gpu up -d`.
  ray-gpu:
    <<: *parkzero
    image: parkzero:cuda
    build: {context: .., dockerfile: docker/Dockerfile.cuda}
    profiles: [gpu]
    depends_on: [ray-head]
    command: ray start --block --address=ray-head:6379 --disable-usage-stats
    deploy:
      resources:
        reservations:
          devices: [{driver: nvidia, count: 1, capabilities: [gpu]}]

volumes:
  runs: {}
  pgdata: {}
  mlartifacts: {}

networks:
  parkzero: {}
