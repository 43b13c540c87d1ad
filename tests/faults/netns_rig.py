"""Network namespaces for the fault tests: hosts of their own on one machine.

``netns_unavailable()`` says why namespaces cannot be made here (not root, no ``ip``, a container
without CAP_SYS_ADMIN), or None; tests skip with that reason. ``pair()`` joins two namespaces by
a veth pair (the partition test cuts it); ``lan()`` puts several on one bridged LAN, as hosts of
a cell spread over machines. Both remove every namespace, and kill what runs in them, on exit,
whatever happened.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
from collections.abc import Iterator, Sequence

__all__ = ["ip", "lan", "netns_unavailable", "pair"]


def ip(*args: str, check: bool = True) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["ip", *args], capture_output=True, text=True, timeout=10, check=check)


def netns_unavailable() -> str | None:
    """Why network namespaces cannot be used here, or None if they can."""
    if shutil.which("ip") is None:
        return "no `ip` command (iproute2) on PATH"
    if os.geteuid() != 0:
        return f"not root (euid {os.geteuid()}): `ip netns add` needs CAP_SYS_ADMIN"
    probe = f"oskprobe{os.getpid()}"
    done = ip("netns", "add", probe, check=False)
    if done.returncode != 0:
        return f"`ip netns add {probe}` failed: {done.stderr.strip() or done.returncode}"
    ip("netns", "del", probe, check=False)
    return None


def _kill_namespace_processes(ns: str) -> None:
    for pid in ip("netns", "pids", ns, check=False).stdout.split():
        with contextlib.suppress(ProcessLookupError, ValueError):
            os.kill(int(pid), signal.SIGKILL)


@contextlib.contextmanager
def _namespaces(names: Sequence[str]) -> Iterator[None]:
    made: list[str] = []
    try:
        for ns in names:
            ip("netns", "add", ns)
            made.append(ns)
        yield
    finally:
        for ns in reversed(made):
            _kill_namespace_processes(ns)
            ip("netns", "del", ns, check=False)  # takes its veth ends (and their peers) with it


def _subnet(n: int) -> str:
    return f"10.{200 + n % 50}.{n % 250}"


@contextlib.contextmanager
def pair() -> Iterator[dict[str, str]]:
    """``dev`` and ``orc`` namespaces joined by a veth pair (dev_if 10.x.y.2 - orc_if 10.x.y.1)."""
    n = os.getpid() % 100000
    net = {"dev": f"oskd{n}", "orc": f"osko{n}", "dev_if": f"vd{n}", "orc_if": f"vo{n}",
           "dev_ip": f"{_subnet(n)}.2", "orc_ip": f"{_subnet(n)}.1"}
    with _namespaces([net["dev"], net["orc"]]):
        ip("link", "add", net["dev_if"], "type", "veth", "peer", "name", net["orc_if"])
        try:
            for side in ("dev", "orc"):
                ip("link", "set", net[f"{side}_if"], "netns", net[side])
                ip("-n", net[side], "addr", "add", f"{net[f'{side}_ip']}/30", "dev", net[f"{side}_if"])
                ip("-n", net[side], "link", "set", net[f"{side}_if"], "up")
                ip("-n", net[side], "link", "set", "lo", "up")
            yield net
        finally:
            if net["dev_if"] in ip("link", "show", check=False).stdout:
                ip("link", "del", net["dev_if"], check=False)


@contextlib.contextmanager
def lan(hosts: Sequence[str]) -> Iterator[dict[str, tuple[str, str]]]:
    """One namespace per host name, all on a bridge (in a namespace of its own, as a switch):
    yields host -> (namespace, address); every host reaches every other, nothing else."""
    n = os.getpid() % 100000
    switch = f"osks{n}"
    spaces = {h: f"osk{i}h{n}" for i, h in enumerate(hosts)}
    out = {h: (spaces[h], f"{_subnet(n + 1)}.{i + 1}") for i, h in enumerate(hosts)}
    with _namespaces([switch, *spaces.values()]):
        ip("-n", switch, "link", "add", "br0", "type", "bridge")
        ip("-n", switch, "link", "set", "br0", "up")
        for i, host in enumerate(hosts):
            ns, addr = out[host]
            port, end = f"p{i}h{n}", f"e{i}h{n}"
            ip("-n", switch, "link", "add", port, "type", "veth", "peer", "name", end, "netns", ns)
            ip("-n", switch, "link", "set", port, "master", "br0", "up")
            ip("-n", ns, "addr", "add", f"{addr}/24", "dev", end)
            ip("-n", ns, "link", "set", end, "up")
            ip("-n", ns, "link", "set", "lo", "up")
        yield out
