"""A local Ray instance that listens on loopback only, checked before any work is given to it.

Why the obvious way fails (Ray 2.61, read in ray/_private): ``ray.init(_node_ip_address=
"127.0.0.1")`` passes the address through ``services.resolve_ip_for_localhost``, which replaces
any loopback address by the machine's interface address unless ``ray_constants.ENABLE_RAY_CLUSTER``
is false. With that interface address as the node IP, the GCS, raylet and workers bind gRPC to
``[::]``, the dashboard agent to ``0.0.0.0`` and the interface address, the runtime-env agent and
the metrics exporters likewise. With the node IP left at 127.0.0.1, every one of them binds
loopback only (GCS, raylet, workers and the driver as ``::ffff:127.0.0.1``).

``ENABLE_RAY_CLUSTER`` is read from ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER`` once, when
``ray._private.ray_constants`` is imported. So we set the variable to 0 (for this process's import
of Ray and for every process Ray starts), and if Ray was already imported we set the constant it
was read into as well. Both are put back when the instance stops, so nothing of it reaches a later
``ray.init(address=...)``: joining a cluster needs the real node address. After ``ray.init`` the
node IP and the listeners of the whole process tree are checked; anything off loopback stops Ray
and raises before a single task runs.
"""

from __future__ import annotations

import os
import sys

import psutil

from parkzero.distributed.processes import listeners, run_processes
from parkzero.errors import ParkzeroError

LOOPBACK_ENV = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"
LOOPBACK_IP = "127.0.0.1"

_saved: dict | None = None  # what start() changed, for stop() to put back


class LoopbackError(ParkzeroError, RuntimeError):
    """The local Ray instance would listen on an address outside loopback."""


def _constants():
    """ray._private.ray_constants if Ray has been imported in this process, else None."""
    return sys.modules.get("ray._private.ray_constants")


def _restore() -> None:
    global _saved
    if _saved is None:
        return
    if _saved["env"] is None:
        os.environ.pop(LOOPBACK_ENV, None)
    else:
        os.environ[LOOPBACK_ENV] = _saved["env"]
    constants = _constants()
    if constants is not None and _saved["constant"] is not None:
        constants.ENABLE_RAY_CLUSTER = _saved["constant"]
    _saved = None


def start(num_cpus: int | None = None, temp_dir: str | None = None) -> None:
    """ray.init a local instance: loopback only, no dashboard, no log forwarding."""
    global _saved
    _restore()
    _saved = {"env": os.environ.get(LOOPBACK_ENV), "constant": None}
    os.environ[LOOPBACK_ENV] = "0"
    constants = _constants()
    if constants is not None:  # imported before us: the variable alone comes too late here
        _saved["constant"] = constants.ENABLE_RAY_CLUSTER
        constants.ENABLE_RAY_CLUSTER = False
    import ray

    try:
        ray.init(
            num_cpus=num_cpus or os.cpu_count(),
            include_dashboard=False,
            _node_ip_address=LOOPBACK_IP,
            log_to_driver=False,
            _temp_dir=temp_dir,
        )
        check()
    except BaseException:
        stop()
        raise


def _session_dir() -> str | None:
    # Ray's daemons name the session directory on their command lines; it is unique per instance,
    # where the temp dir (default /tmp/ray) may be shared with other instances on this machine.
    node = getattr(sys.modules.get("ray._private.worker"), "_global_node", None)
    getter = getattr(node, "get_session_dir_path", None)
    return getter() if callable(getter) else None


def check() -> None:
    """LoopbackError unless the node IP is 127.0.0.1 and no process of this Ray instance (this
    process, and the daemons of its session with their children) listens outside loopback."""
    import ray

    node_ip = ray.util.get_node_ip_address()
    session = _session_dir()
    procs = run_processes(None, session) if session else run_processes(os.getpid())
    procs.append(psutil.Process())
    exposed = [str(x) for x in listeners(procs) if not x.loopback]
    if node_ip != LOOPBACK_IP or exposed:
        raise LoopbackError(
            f"local Ray would listen outside loopback (node IP {node_ip}"
            + (f"; {', '.join(exposed)}" if exposed else "")
            + f"); refusing to run. Is {LOOPBACK_ENV} honoured by this Ray {ray.__version__}?"
        )


def stop() -> None:
    """ray.shutdown, then put back the environment and constant that start() changed."""
    import ray

    try:
        ray.shutdown()
    finally:
        _restore()
