"""The processes of one training run and the sockets they listen on (psutil; no Ray here).

A local run is the driver plus what Ray starts for it: GCS, raylet, the agents, the workers. Most are
the driver's descendants, but a process that outlives its parent is re-parented to init, so the run
is also found by its Ray temp/session directory, which every Ray daemon names on its command line.
`parkzero.distributed.local_ray` checks the listeners when it starts Ray; the socket test and
`scripts/fault_campaign.py` use the same lists to inspect and to kill a whole run.
"""

from __future__ import annotations

import contextlib
import ipaddress
import os
import signal
from collections.abc import Iterable
from dataclasses import dataclass

import psutil


@dataclass(frozen=True, slots=True)
class Listener:
    """One listening TCP socket of one process."""

    pid: int
    process: str  # short name: the command line's first words
    ip: str
    port: int

    @property
    def loopback(self) -> bool:
        return is_loopback(self.ip)

    def __str__(self) -> str:
        host = f"[{self.ip}]" if ":" in self.ip else self.ip
        return f"{host}:{self.port} ({self.process}, pid {self.pid})"


def is_loopback(ip: str) -> bool:
    """127.0.0.0/8, ::1, and IPv4-mapped loopback (::ffff:127.0.0.1, how Ray's gRPC binds it).
    The wildcards 0.0.0.0 and :: are every interface, so they are not loopback."""
    try:
        addr = ipaddress.ip_address(ip.split("%", 1)[0])
    except ValueError:
        return False
    if isinstance(addr, ipaddress.IPv6Address) and addr.ipv4_mapped is not None:
        addr = addr.ipv4_mapped
    return addr.is_loopback


def _name(proc: psutil.Process) -> str:
    try:
        cmdline = proc.cmdline()
    except psutil.Error:
        return "?"
    if not cmdline:
        return proc.name() if proc.is_running() else "?"
    # Ray's workers rename themselves ("ray::SelfPlayWorker.play"); daemons are binaries or
    # python running a script, named here by the binary, or the interpreter and the script.
    words = [os.path.basename(w.strip()) for w in cmdline[:2] if w.strip() and w[0] != "-"]
    return " ".join(words)[:80]


def run_processes(root_pid: int | None, marker: str | None = None) -> list[psutil.Process]:
    """root_pid and its descendants, plus every process whose command line contains `marker`
    (a run's Ray temp dir) and their descendants; processes that are gone are left out."""
    found: dict[int, psutil.Process] = {}
    roots: list[psutil.Process] = []
    if root_pid is not None:
        with contextlib.suppress(psutil.Error):
            roots.append(psutil.Process(root_pid))
    if marker:
        for proc in psutil.process_iter(["cmdline"]):
            try:
                if marker in " ".join(proc.info["cmdline"] or []):
                    roots.append(proc)
            except psutil.Error:
                continue
    for proc in roots:
        found[proc.pid] = proc
        try:
            for child in proc.children(recursive=True):
                found[child.pid] = child
        except psutil.Error:
            continue
    return [found[pid] for pid in sorted(found)]


def listeners(procs: Iterable[psutil.Process]) -> list[Listener]:
    """Every listening TCP socket (IPv4 and IPv6) of the given processes."""
    out: list[Listener] = []
    for proc in procs:
        try:
            conns = proc.net_connections(kind="inet")
        except psutil.Error:
            continue
        name = _name(proc)
        for conn in conns:
            if conn.status == psutil.CONN_LISTEN and conn.laddr:
                out.append(Listener(proc.pid, name, conn.laddr.ip, conn.laddr.port))
    return out


def kill_all(procs: Iterable[psutil.Process]) -> int:
    """SIGKILL each process (kill -9); returns how many were still alive to kill."""
    killed = 0
    for proc in procs:
        try:
            proc.send_signal(signal.SIGKILL)
            killed += 1
        except psutil.Error:
            continue
    return killed
