"""Hydra plumbing shared by the entry points: where conf/ is, composing it (for the tools and for
scripts), and a console-script `main` that turns bad input into one line and exit code 2.

The tools get their objects from `parkzero.composition`, which takes the composed config as plain
data; this module (and cli/ as a whole) is the only place that imports hydra and omegaconf.
"""

from __future__ import annotations

import importlib.resources
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import hydra
from hydra import compose as hydra_compose
from hydra import initialize_config_dir
from hydra._internal.utils import get_args_parser  # hydra.main's own command-line parser
from hydra.errors import HydraException, MissingConfigException
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import ConfigAttributeError, ConfigKeyError, OmegaConfBaseException

from parkzero.cli.schema import register
from parkzero.errors import ParkzeroError

# Flags after which Hydra does not compose the job's config the usual way: left to Hydra itself.
_HYDRA_OWN = ("help", "hydra_help", "version", "shell_completion", "info", "experimental_rerun")


def conf_dir() -> Path:
    """The conf/ tree, the package parkzero.conf: the repository's conf/ in an editable install
    (setup.py maps the package there), its copy inside the package in a wheel's."""
    return Path(str(importlib.resources.files("parkzero.conf")))


def compose(config_name: str, overrides: Sequence[str] = ()) -> DictConfig:
    """conf/<config_name>.yaml with overrides, as the tool of that name composes it."""
    register(config_name)
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        return hydra_compose(config_name=config_name, overrides=list(overrides))


def plain(cfg: Any) -> dict:
    """A composed config as plain data, interpolations resolved (what composition takes)."""
    return OmegaConf.to_container(cfg, resolve=True)  # type: ignore[return-value]


def compose_plain(config_name: str, overrides: Sequence[str] = ()) -> dict:
    """compose, as plain data."""
    return plain(compose(config_name, overrides))


def one_line(err: BaseException) -> str:
    """A Hydra / OmegaConf composition error as one line that names the setting."""
    if isinstance(err, MissingConfigException) and err.missing_cfg_file:
        group, _, option = err.missing_cfg_file.rpartition("/")
        options = [o for o in err.options or () if not o.endswith("_schema")]
        if group and options:
            return f"{group}={option}: no such option; one of {options}"
        return f"no config {err.missing_cfg_file!r}"
    cause = err if isinstance(err, OmegaConfBaseException) else err.__cause__
    if isinstance(cause, OmegaConfBaseException) and getattr(cause, "full_key", None):
        key = str(cause.full_key)
        if isinstance(cause, (ConfigKeyError, ConfigAttributeError)):
            owner = getattr(cause, "object_type", None)
            where = f" ({owner.__name__})" if isinstance(owner, type) else ""
            return f"{key} is not a setting of {key.rpartition('.')[0] or 'the config'}{where}"
        msg = str(getattr(cause, "msg", cause)).strip().splitlines()[0]
        return f"{key}: {msg}"
    return " ".join(str(err).split())


def run_cli(name: str, body: Callable[[], int | None]) -> int:
    """Run a CLI body; known user errors become one line on stderr and exit code 2."""
    try:
        return int(body() or 0)
    except (ParkzeroError, FileNotFoundError) as err:
        print(f"{name}: error: {err}", file=sys.stderr)
        return 2


def rewrite_scalar_group(argv: list[str], key: str, field: str) -> list[str]:
    """`scenario=FILE` reads better than `scenario.file=FILE`; Hydra needs the latter."""
    out = []
    for arg in argv:
        if arg.startswith(f"{key}="):
            out.append(f"{key}.{field}={arg[len(key) + 1 :]}")
        else:
            out.append(arg)
    return out


def _job_overrides(argv: list[str]) -> list[str] | None:
    """The overrides of the job's config in a command line, or None where Hydra itself answers
    (--help, multirun, ...): parsed by Hydra's own parser, less those of hydra's config."""
    try:
        args = get_args_parser().parse_args(argv)
    except SystemExit:
        return None  # Hydra reports its own usage errors
    if args.multirun or any(getattr(args, flag, None) for flag in _HYDRA_OWN):
        return None
    if args.config_name or args.config_path or args.config_dir:
        return None
    return [o for o in args.overrides if not o.lstrip("+~").startswith(("hydra.", "hydra/"))]


def check_composes(tool: str, config_name: str, argv: list[str]) -> int:
    """Compose conf/<config_name>.yaml with argv's overrides first, so that a bad key or value is
    one line and exit code 2 rather than Hydra's report (several lines and exit code 1)."""
    overrides = _job_overrides(argv)
    if overrides is None:
        return 0
    try:
        compose(config_name, overrides)
    except (HydraException, OmegaConfBaseException) as err:
        print(f"{tool}: error: {one_line(err)}", file=sys.stderr)
        return 2
    return 0


def entry_point(
    tool: str,
    config_name: str,
    body: Callable[[DictConfig], int | None],
    argv_rewrite: Callable[[list[str]], list[str]] | None = None,
) -> Callable[[], None]:
    """A console-script `main` for a Hydra tool: compose conf/<config_name>.yaml (with its schemas)
    and the command line, run body(cfg), turn user errors into one line and exit code 2.
    `--cfg job` prints the whole composed config, every setting with its value."""

    @hydra.main(config_path=str(conf_dir()), config_name=config_name, version_base="1.3")
    def _hydra_main(cfg: DictConfig) -> None:
        code = run_cli(tool, lambda: body(cfg))
        if code:
            sys.exit(code)

    def main() -> None:
        argv = sys.argv[1:]
        if argv_rewrite is not None:
            argv = argv_rewrite(argv)
        register(config_name)
        code = check_composes(tool, config_name, argv)
        if code:
            sys.exit(code)
        sys.argv = [sys.argv[0], *argv]
        _hydra_main()

    return main


__all__ = [
    "compose",
    "compose_plain",
    "conf_dir",
    "entry_point",
    "one_line",
    "plain",
    "rewrite_scalar_group",
    "run_cli",
]
