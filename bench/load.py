#!/usr/bin/env python3
"""Benchmark: the orchestrator under load (issue 7, item 7).

The demo cell's four devices run in one ``opcua-skills cell up --free-ports`` subprocess (real
time, as on a plant; their journals go to a temporary state directory). The orchestrator (this
process) runs the demo task repeatedly - ``opcua_skills.demo.paper_tree``: SafetyOk over "axis to
a position, then the robot to a pose", with the axis target and the robot pose alternating from
cycle to cycle (written to the ParameterSets first, so every cycle really moves). Phases
alternate on the same servers: *baseline* (no other client) and *load* (a second subprocess with
``--clients`` asyncua clients, default 50, each subscribed to every variable of the loaded
devices, default the axis). Side by side in the same run, ``--rounds`` times.

Figures (README: Benchmarks):
- ``load_tick_p99_ms``: the orchestrator's tick duration p99 under load; baseline: the same
  ticks in the baseline phases.
- ``load_failed_skills``: skill runs that failed (a RemoteSkill leaf FAILURE in the trace, a task
  that did not succeed, or a failed run in the devices' journals); baseline null. Must be 0.
- ``secure_call_ms``: a trivial method call signed and encrypted (Basic256Sha256, an Operator
  logged in) against the same call on an open server, interleaved in the same run
  (``bench/secure.py``, which also has the other policies, Sign only, and the connect cost).

The table also shows the tick p50, the cycle time, the RemoteSkill start latency (first tick ->
running seen), the notifications the clients received, and the journal's cost per transition.
Prints a table, then as its LAST line one JSON object. ``--quick``: a small run (smoke test).
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import logging
import os
import signal
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from asyncua import Client, ua  # noqa: E402
from report import QUICK_NOTE, figure, finish, machine, pct  # bench/report.py
from secure import measure_secure_call  # bench/secure.py

from opcua_skills.client import Module  # noqa: E402
from opcua_skills.client.cell import write_task_parameters  # noqa: E402
from opcua_skills.client.remote import RemoteSkill  # noqa: E402
from opcua_skills.demo import CELL_FILE, paper_tree  # noqa: E402
from opcua_skills.model import load_cell  # noqa: E402
from opcua_skills.server.journal import Journal, read_journal  # noqa: E402

AXIS_TARGETS = (0.3, 0.6)
ROBOT_POSES = ({"X": 0.45, "Y": 0.1, "Z": 0.55}, {"X": 0.4, "Y": -0.1, "Z": 0.6})


# -- the load: N clients subscribed to every variable (a subprocess: --clients-worker) -----------


async def variables_under(client: Client, root: Any) -> list[Any]:
    """Every Variable node below ``root`` (breadth first, following hierarchical references)."""
    found, frontier, seen = [], [root], set()
    while frontier:
        node = frontier.pop()
        for child in await node.get_children(refs=ua.ObjectIds.HierarchicalReferences):
            if child.nodeid in seen:
                continue
            seen.add(child.nodeid)
            cls = await child.read_node_class()
            if cls == ua.NodeClass.Variable:
                found.append(child)
            if cls in (ua.NodeClass.Object, ua.NodeClass.Variable):
                frontier.append(child)
    return found


class Counter:
    def __init__(self) -> None:
        self.n = 0

    def datachange_notification(self, node: Any, val: Any, data: Any) -> None:
        self.n += 1


async def clients_worker(endpoints: list[str], devices: list[str], n: int, interval_ms: float) -> None:
    """Connect n clients to every endpoint that serves one of ``devices``, subscribe each to every
    variable of those devices, print ``ready <items>``, then until SIGTERM; print ``count <n>``."""
    logging.basicConfig(level=logging.CRITICAL)
    targets: list[tuple[str, list[ua.NodeId]]] = []
    for ep in endpoints:  # browse once per device, reuse the NodeIds
        async with Client(ep, timeout=10) as c:
            for dev in devices:
                try:
                    idx = await c.get_namespace_index(f"urn:opcua-skills:{dev}")
                except ValueError:
                    continue
                nodes = await variables_under(c, c.get_node(ua.NodeId(dev, idx)))
                targets.append((ep, [v.nodeid for v in nodes]))
    counter = Counter()
    clients: list[Client] = []
    stop = asyncio.Event()
    asyncio.get_running_loop().add_signal_handler(signal.SIGTERM, stop.set)

    async def one(ep: str, nodeids: list[ua.NodeId]) -> None:
        c = Client(ep, timeout=10)
        await c.connect()
        clients.append(c)
        sub = await c.create_subscription(interval_ms, counter)
        for i in range(0, len(nodeids), 500):
            await sub.subscribe_data_change([c.get_node(x) for x in nodeids[i:i + 500]], queuesize=1)

    for ep, nodeids in targets:
        for i in range(0, n, 10):  # ten at a time: connecting is the expensive part
            await asyncio.gather(*(one(ep, nodeids) for _ in range(min(10, n - i))))
    print(f"ready {sum(len(x) for _, x in targets) * n} {len(clients)}", flush=True)
    await asyncio.sleep(1.0)  # the initial values are not load
    start = counter.n
    t0 = time.perf_counter()
    await stop.wait()
    print(f"count {counter.n - start} {time.perf_counter() - t0:.3f}", flush=True)
    for c in clients:
        with contextlib.suppress(Exception):
            await asyncio.wait_for(c.disconnect(), 2)


class Load:
    """The clients-worker subprocess of this script."""

    def __init__(self, endpoints: list[str], devices: list[str], n: int, interval_ms: float) -> None:
        self.args = [sys.executable, __file__, "--clients-worker", "--clients", str(n), "--interval-ms",
                     str(interval_ms), "--load-devices", ",".join(devices), *endpoints]
        self.proc: asyncio.subprocess.Process | None = None
        self.items = 0
        self.notifications = 0
        self.seconds = 0.0

    async def start(self) -> None:
        self.proc = await asyncio.create_subprocess_exec(*self.args, stdout=asyncio.subprocess.PIPE,
                                                         stderr=asyncio.subprocess.DEVNULL)
        assert self.proc.stdout is not None
        async with asyncio.timeout(300):
            line = (await self.proc.stdout.readline()).decode().split()
        if not line or line[0] != "ready":
            raise RuntimeError(f"the load clients did not start (exit {await self.proc.wait()})")
        self.items = int(line[1])
        await asyncio.sleep(1.2)

    async def stop(self) -> None:
        if self.proc is None:
            return
        assert self.proc.stdout is not None
        self.proc.terminate()
        with contextlib.suppress(TimeoutError):
            async with asyncio.timeout(30):
                for raw in [await self.proc.stdout.readline()]:
                    parts = raw.decode().split()
                    if parts and parts[0] == "count":
                        self.notifications += int(parts[1])
                        self.seconds += float(parts[2])
                await self.proc.wait()
        if self.proc.returncode is None:
            self.proc.kill()
            await self.proc.wait()
        self.proc = None


# -- the servers and the orchestrator ---------------------------------------------------------


async def start_cell(state: Path) -> tuple[asyncio.subprocess.Process, list[str]]:
    env = dict(os.environ, OPCUA_SKILLS_STATE_DIR=str(state))
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "opcua_skills.cli", "cell", "up", str(CELL_FILE), "--free-ports",
        stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.DEVNULL, env=env)
    assert proc.stdout is not None
    endpoints = []
    async with asyncio.timeout(120):
        while True:
            line = (await proc.stdout.readline()).decode()
            if not line:
                raise RuntimeError("the cell's servers ended")
            if " at opc.tcp://" in line and not line.startswith(" "):
                endpoints.append(line.split(" at ", 1)[1].strip())
            if line.startswith("cell "):
                return proc, endpoints


class Phase:
    def __init__(self, name: str) -> None:
        self.name = name
        self.ticks: list[float] = []
        self.cycles: list[float] = []
        self.starts: list[float] = []
        self.failed_leaves = 0
        self.failed_tasks: list[str] = []


async def cycle(module: Module, cell: Any, i: int, phase: Phase, timeout: float) -> None:
    """One run of the demo task with this cycle's axis target and robot pose."""
    target = AXIS_TARGETS[i % 2]
    task = cell.model_copy(deep=True)
    task.task.parameters = {"Robot.MoveTo": dict(ROBOT_POSES[i % 2]), "Axis.MoveAbsolute": {"Target": target}}
    await write_task_parameters(module, task)
    tree = paper_tree(module, task)
    skills = {n.name for n in tree.iterate() if isinstance(n, RemoteSkill)}
    t0 = time.perf_counter()
    result = await module.run(tree, blackboard={"axis_target": target}, timeout=timeout, period=0.1)
    phase.cycles.append(time.perf_counter() - t0)
    phase.ticks += result.tick_durations
    phase.failed_leaves += sum(1 for e in result.trace
                               if e.status == "FAILURE" and e.path.rsplit("/", 1)[-1] in skills)
    for n in tree.iterate():
        if isinstance(n, RemoteSkill) and "running_seen" in n.stamps:
            phase.starts.append(n.stamps["running_seen"] - n.stamps["ticked"])
    if not result.ok:
        phase.failed_tasks.append(f"{phase.name} cycle {i}: {result}")


def journal_failures(state: Path) -> list[str]:
    """Failed skill runs in every device journal under ``state``: Stopped with result Failure, or
    Aborted (Stopped with result Halted is a halt by the tree - e.g. Skill_BT's reactive C_post)."""
    return [f"{ln.entry['device']}.{ln.entry['skill']} {ln.entry['to']} (result {ln.entry.get('result')}): "
            f"{ln.entry.get('failure_reason')} #{ln.entry['seq']}"
            for path in sorted(state.glob("*/journal.jsonl")) for ln in read_journal(path)
            if ln.entry is not None and (ln.entry.get("to") == "Aborted"
                                         or (ln.entry.get("to") == "Stopped" and ln.entry.get("result") != "Halted"))]


def journal_cost(n: int) -> tuple[float, float]:
    """Microseconds per journalled transition: non-terminal (write) and terminal (write + fsync)."""
    with tempfile.TemporaryDirectory() as tmp, Journal(Path(tmp) / "j.jsonl", "Axis") as j:
        t = time.perf_counter()
        for _ in range(n):
            j.transition("MoveAbsolute", "Execute", "Completing", "StateComplete")
        plain = (time.perf_counter() - t) / n * 1e6
        t = time.perf_counter()
        for _ in range(max(n // 10, 1)):
            j.transition("MoveAbsolute", "Completing", "Completed", "StateComplete", result="Success",
                         failure_reason="", results={"ReachedPosition": 0.3})
        terminal = (time.perf_counter() - t) / max(n // 10, 1) * 1e6
    return plain, terminal


async def main(args: argparse.Namespace) -> None:
    logging.basicConfig(level=logging.ERROR)
    logging.getLogger("asyncua").setLevel(logging.CRITICAL)
    cell, _specs = load_cell(CELL_FILE)
    phases = {"baseline": Phase("baseline"), "load": Phase("load")}
    with tempfile.TemporaryDirectory(prefix="load-state-") as tmp:
        state = Path(tmp)
        proc, endpoints = await start_cell(state)
        load = Load(endpoints, args.load_devices.split(","), args.clients, args.interval_ms)
        journal_before: list[str] = []
        journalled: list[str] = []
        try:
            async with Module.connect(endpoints, name=cell.cell, connect_timeout=30) as module:
                await cycle(module, cell, 1, Phase("warm-up"), args.timeout)  # PowerOn, first moves
                journal_before = journal_failures(state)
                i = 0
                for _ in range(args.rounds):
                    for name in ("baseline", "load"):
                        if name == "load":
                            await load.start()
                        try:
                            for _ in range(args.cycles):
                                await cycle(module, cell, i, phases[name], args.timeout)
                                i += 1
                        finally:
                            if name == "load":
                                await load.stop()
                journalled = journal_failures(state)[len(journal_before):]  # before the servers stop
        finally:
            await load.stop()
            proc.terminate()
            try:
                await asyncio.wait_for(proc.wait(), 20)
            except TimeoutError:
                proc.kill()
                await proc.wait()
    base, loaded = phases["baseline"], phases["load"]
    failed = loaded.failed_leaves + len(loaded.failed_tasks)
    failed_all = max(base.failed_leaves + failed, len(journalled))
    plain_us, terminal_us = journal_cost(2000 if args.quick else 20000)
    secure = await measure_secure_call(rounds=2 if args.quick else 6, per_round_s=0.2 if args.quick else 1.0)
    secure_ms = secure["secure call Basic256Sha256 SignAndEncrypt"]["median_ms"]
    open_ms = secure["open call"]["median_ms"]
    figures = [
        figure("load_tick_p99_ms", pct(loaded.ticks, 99) * 1000, "ms", baseline=pct(base.ticks, 99) * 1000,
               baseline_name="same run without the load clients", digits=3),
        figure("load_failed_skills", failed_all, "skills", digits=0),
        figure("secure_call_ms", secure_ms, "ms", baseline=open_ms, baseline_name="the same call without security"),
    ]
    rate = load.notifications / load.seconds if load.seconds else 0.0
    print(f"orchestrator under load; {machine()}; "
          f"{args.clients} clients on {args.load_devices} ({load.items} monitored items, publishing "
          f"{args.interval_ms:g} ms), {args.rounds} x ({args.cycles} baseline + {args.cycles} load cycles)"
          + (QUICK_NOTE if args.quick else ""))
    print(f"  {'phase':<9} {'cycles':>6} {'ticks':>6} {'tick p50 ms':>11} {'tick p99 ms':>11} "
          f"{'cycle s':>8} {'start p50 ms':>12} {'start p99 ms':>12} {'failed':>6}")
    for p in (base, loaded):
        print(f"  {p.name:<9} {len(p.cycles):>6} {len(p.ticks):>6} {pct(p.ticks, 50) * 1000:>11.3f} "
              f"{pct(p.ticks, 99) * 1000:>11.3f} {pct(p.cycles, 50):>8.2f} {pct(p.starts, 50) * 1000:>12.2f} "
              f"{pct(p.starts, 99) * 1000:>12.2f} {p.failed_leaves + len(p.failed_tasks):>6}")
    print(f"  load clients received {load.notifications} notifications in {load.seconds:.1f} s ({rate:.0f}/s); "
          f"journals: {len(journalled)} failed runs during the bench")
    print(f"  journal cost per transition: {plain_us:.1f} us (write), {terminal_us:.1f} us at a terminal state "
          "(write + fsync)")
    for why in base.failed_tasks + loaded.failed_tasks + journalled:
        print(f"  failed: {why}")
    print(f"  a method call signed and encrypted: {secure_ms:.3f} ms, open: {open_ms:.3f} ms "
          f"({secure_ms / open_ms:.2f}x)")
    finish("load", figures)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a small run (smoke test): 5 clients, 1 round of 1+1")
    parser.add_argument("--clients", type=int, default=None, help="load clients (default 50; quick 5)")
    parser.add_argument("--rounds", type=int, default=None, help="baseline+load rounds (default 3; quick 1)")
    parser.add_argument("--cycles", type=int, default=None, help="task cycles per phase (default 4; quick 1)")
    parser.add_argument("--load-devices", default="Axis", help="devices whose variables the clients watch "
                        "(comma-separated; default Axis; e.g. Safety,Axis,Robot,HMI)")
    parser.add_argument("--interval-ms", type=float, default=50.0, help="the clients' publishing interval")
    parser.add_argument("--timeout", type=float, default=60.0, help="per task cycle")
    parser.add_argument("--clients-worker", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("endpoints", nargs="*", help=argparse.SUPPRESS)
    a = parser.parse_args()
    if a.clients_worker:
        asyncio.run(clients_worker(a.endpoints, a.load_devices.split(","), a.clients, a.interval_ms))
    else:
        a.clients = a.clients if a.clients is not None else (5 if a.quick else 50)
        a.rounds = a.rounds if a.rounds is not None else (1 if a.quick else 3)
        a.cycles = a.cycles if a.cycles is not None else (1 if a.quick else 4)
        asyncio.run(main(a))
