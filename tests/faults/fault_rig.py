"""Real processes for the fault tests: ``opcua-skills serve`` as a subprocess, its journal, events.

A ``Served`` device is ``python -m opcua_skills.cli serve FILE --port P --state-dir DIR``
(optionally inside a network namespace, optionally ``--register URL`` with a discovery server);
the first start takes an OS-chosen port (``--port 0``, read back from the banner ``<Device> at
opc.tcp://...``) and a restart reuses it, so that the orchestrator's connection finds the device
again. The subprocess inherits ``PYTHONPATH``.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import re
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from asyncua import Client, ua

from opcua_skills.bt import AsyncAction, Fallback, ForceFailure, Node, Retry
from opcua_skills.server.journal import read_journal

ROOT = Path(__file__).resolve().parents[2]
DEVICES = ROOT / "opcua_skills" / "devices"
STARTUP_TIMEOUT = 60.0
FAILURE_BOUND_S = 2.0  # DESIGN section 7: a lost link fails the leaf within 2 s
BANNER = re.compile(r"^(\w+) at (opc\.tcp://\S+)")


class Served:
    """One ``opcua-skills serve`` subprocess; ``start()`` again after ``kill()`` restarts it."""

    def __init__(self, device_file: Path, state_dir: Path, *, host: str = "127.0.0.1",
                 netns: str | None = None, register: str | None = None) -> None:
        self.file = device_file
        self.register = register
        self.state_dir = state_dir
        self.host = host
        self.netns = netns
        self.port = 0
        self.endpoint = ""
        self.device = ""
        self.proc: asyncio.subprocess.Process | None = None
        self.starts = 0

    def journal_path(self, device: str | None = None) -> Path:
        return self.state_dir / (device or self.device) / "journal.jsonl"

    async def start(self) -> str:
        """Start (on the port of the first start) and wait until it serves; returns the endpoint."""
        cmd = [sys.executable, "-m", "opcua_skills.cli", "serve", str(self.file), "--host", self.host,
               "--port", str(self.port), "--state-dir", str(self.state_dir)]
        if self.register:
            cmd += ["--register", self.register]
        if self.netns:
            cmd = ["ip", "netns", "exec", self.netns, *cmd]
        self.proc = await asyncio.create_subprocess_exec(*cmd, stdout=asyncio.subprocess.PIPE,
                                                         stderr=asyncio.subprocess.DEVNULL, env=dict(os.environ))
        assert self.proc.stdout is not None
        async with asyncio.timeout(STARTUP_TIMEOUT):
            while True:
                raw = await self.proc.stdout.readline()
                if not raw:
                    raise RuntimeError(f"serve {self.file.name} ended before serving (exit {await self.proc.wait()})")
                line = raw.decode()
                m = BANNER.match(line)
                if m:
                    self.device, self.endpoint = m.group(1), m.group(2)
                    self.port = int(self.endpoint.rsplit(":", 1)[1].strip("/"))
                if line.startswith("serving"):
                    break
        self.starts += 1
        return self.endpoint

    def kill(self) -> None:
        """SIGKILL: no clean-up, no flush, nothing the process could still do."""
        assert self.proc is not None
        with contextlib.suppress(ProcessLookupError):
            os.kill(self.proc.pid, signal.SIGKILL)

    async def wait_dead(self) -> None:
        if self.proc is not None:
            await asyncio.wait_for(self.proc.wait(), 10)

    async def stop(self) -> None:
        if self.proc is not None and self.proc.returncode is None:
            self.proc.terminate()
            try:
                await asyncio.wait_for(self.proc.wait(), 10)
            except TimeoutError:
                self.proc.kill()
                await self.proc.wait()

    def journal(self, device: str | None = None) -> list[dict[str, Any]]:
        """Every readable entry of the device's journal, in order."""
        return [ln.entry for ln in read_journal(self.journal_path(device)) if ln.entry is not None]


def transitions(entries: Sequence[dict[str, Any]], skill: str | None = None) -> list[tuple[str, str, str]]:
    """(skill, from, to) of every transition line (not the started/restarted notes)."""
    return [(e["skill"], e["from"], e["to"]) for e in entries
            if "event" not in e and (skill is None or e["skill"] == skill)]


class EventLog:
    """Every SkillTransitionEventType a plain asyncua client receives from the Server object."""

    def __init__(self) -> None:
        self.events: list[tuple[str, str, str]] = []
        self.changed = asyncio.Event()

    def event_notification(self, event: Any) -> None:
        self.events.append((str(event.SkillName), event.FromState.Text, event.ToState.Text))
        self.changed.set()

    async def subscribe(self, client: Client) -> None:
        types = await client.get_namespace_index("urn:opcua-skills:types")
        params = ua.CreateSubscriptionParameters(RequestedPublishingInterval=0, RequestedLifetimeCount=1000,
                                                 RequestedMaxKeepAliveCount=10, MaxNotificationsPerPublish=0,
                                                 PublishingEnabled=True, Priority=0)
        sub = await client.create_subscription(params, self)
        evtype = client.get_node(ua.NodeId("SkillTransitionEventType", types))
        await sub.subscribe_events(client.nodes.server, evtype)

    async def wait_for(self, item: tuple[str, str, str], timeout: float = 10.0) -> None:
        async with asyncio.timeout(timeout):
            while item not in self.events:
                self.changed.clear()
                await self.changed.wait()


def pause(seconds: float) -> Node:
    """A leaf that succeeds after ``seconds``."""
    async def wait() -> bool:
        await asyncio.sleep(seconds)
        return True

    return AsyncAction(wait, name=f"Pause{seconds:g}s")


def retrying(module: Any, skill: str, **params: object) -> Node:
    """``Retry(Fallback(skill, ForceFailure(Pause 0.3 s)), 60)``: retry with back-off."""
    return Retry(Fallback("Attempt", [module.skill(skill, **params), ForceFailure(pause(0.3), name="BackOff")]),
                 60, name="RetryWithBackOff")
