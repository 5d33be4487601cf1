"""parkzero-train: distributed actor-learner training (Hydra main)."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from parkzero.cli.config import entry_point, plain
from parkzero.distributed.progress import LiveDisplay
from parkzero.errors import ConfigError
from parkzero.tracking import require_reachable


def _resumed_config(cfg: DictConfig) -> tuple[DictConfig, Path]:
    """The run's own stored config, with only what this command line overrode on top."""
    run_dir = Path(str(cfg.resume)).expanduser().resolve()
    stored = run_dir / "config.yaml"
    if not stored.exists():
        raise ConfigError(f"resume: {run_dir} has no config.yaml; is it a parkzero run directory?")
    base = OmegaConf.load(stored)
    for override in HydraConfig.get().overrides.task:
        key, _, value = override.partition("=")
        key = key.lstrip("+~")
        if key in ("resume", "display"):
            continue
        OmegaConf.update(base, key, OmegaConf.select(cfg, key), merge=False, force_add=True)
    base.resume = str(run_dir)
    base.run_dir = str(run_dir)
    return base, run_dir


def train_main(cfg: DictConfig) -> int:
    display_on = bool(cfg.display)
    if cfg.resume:
        cfg, run_dir = _resumed_config(cfg)
        resume = True
    else:
        run_dir = Path(cfg.run_dir or f"runs/{time.strftime('%Y-%m-%d_%H-%M-%S')}").resolve()
        if (run_dir / "run.json").exists():
            raise ConfigError(
                f"run_dir: {run_dir} already holds a run; use resume={run_dir} to continue it"
            )
        cfg.run_dir = str(run_dir)
        resume = False
    if cfg.tracking.uri:  # before torch and Ray load: a server that is not there fails in seconds
        require_reachable(cfg.tracking.uri)
    # The driver and the run's setup import torch and Ray, about 5-15 s on this machine
    # (python -X importtime -c 'import parkzero.distributed.driver'): loaded after the probe.
    from parkzero.distributed.driver import train
    from parkzero.distributed.setup import training_setup

    setup = training_setup(plain(cfg))
    with LiveDisplay(enabled=display_on) as display:
        summary = train(setup, run_dir, resume, display)
    info = json.loads((run_dir / "run.json").read_text())
    print(
        json.dumps(
            {
                "run_id": info["mlflow_run_id"],
                "run_dir": str(run_dir),
                "learner_step": summary["step"],
                "episodes": summary["episodes"],
                "last_eval": summary["last_eval"],
                "model": summary["model"],
            }
        )
    )
    ui = (
        f"mlflow ui --backend-store-uri {info['mlflow_tracking_uri']}"
        if info["mlflow_tracking_uri"].startswith("sqlite")
        else f"open {info['mlflow_tracking_uri']}"
    )
    print(
        f"MLflow run {info['mlflow_run_id']} in {run_dir}\n  inspect: {ui}\n  resume:  parkzero-train resume={run_dir}",
        file=sys.stderr,
    )
    return 0


main = entry_point("parkzero-train", "train", train_main)


if __name__ == "__main__":
    main()
