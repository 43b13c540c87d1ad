#!/usr/bin/env python3
"""Benchmark: a generated cell of N test-double devices with 10 skills each (issue 19).

Each cell is served by ``opcua-skills serve --shared`` - all devices of a process on one asyncua
server - in one process, and the N = 100 cell also over 2 processes; one orchestrator (this
process, a ``Module``) connects once per server. Every figure is side by side with the N = 1
cell of the same run:

- ``scale_rss_mb_per_device_n100``: RSS of the whole cell (every serve process plus the
  orchestrator) beyond the N = 1 cell, divided by 99;
- ``scale_start_s_n100``: from the command to every endpoint answering a Browse;
- ``scale_tick_p99_ms_n100``: the orchestrator's tick with all N*10 skills running under one
  Parallel (the first tick, which starts them all, reported apart);
- ``scale_reaction_p99_ms_n100``: ``ReactiveSequence(Dev0.NoError, Dev<N-1>.S0)``: Dev0's Error
  set by a plain asyncua client, until the orchestrator sees Dev<N-1>.S0 in Stopping;
- ``scale_false_losses``: devices declared lost while the N = 100 cell runs its skills for 60 s
  beside two busy-looping processes;
- ``scale_tick_p99_ms_10_running_n100``: the tick with 10 skills running on the N = 100 cell
  (beside the N = 1 cell's 10): the tick grows with the running leaves, not the known skills;
- ``scale_server_mb_per_device``: one server process, RSS per extra device from 1 to 11 devices,
  beside the same server on asyncua's own node store (``server/nodestore.py`` switched off).

Prints a table (with the machine's load average when the run began and ended), then as its LAST
line one JSON object (DESIGN section 11). ``--quick``: N = 1, 3 (and 3 over 2 processes), short
runs - a smoke test, not a measurement.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import logging
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from asyncua import Client, ua  # noqa: E402
from report import QUICK_NOTE, figure, finish, machine, pct, rss_mb  # bench/report.py

from opcua_skills.bt import Parallel, ReactiveSequence, Repeat  # noqa: E402
from opcua_skills.client import Module  # noqa: E402
from opcua_skills.client.connection import LinkState  # noqa: E402
from opcua_skills.contract import device_uri  # noqa: E402
from opcua_skills.statemachine import State  # noqa: E402

SKILL = """  S{i}:
    parameters:
      Duration: {{type: Double, unit: s, min: 0.0, max: 600.0, default: 0.0}}
    inv: [NoError]
    results: {{Count: {{type: Int32}}}}
"""


def device_file(name: str) -> str:
    """A test-double device with 10 skills, an Error flag and its NoError condition."""
    skills = "".join(SKILL.format(i=i) for i in range(10))
    return (f"device: {name}\ndriver: testdouble\nstate:\n  Counter: {{type: Int32}}\n  Error: {{type: Boolean}}\n"
            f"conditions:\n  NoError: {{predicate: {name.lower()}.no_error, expr: \"not Error\"}}\n"
            f"skills:\n{skills}methods:\n  SetError:\n    inputs: {{Error: {{type: Boolean}}}}\n"
            "options:\n  skills:\n" + "".join(f"    S{i}: {{results: {{Count: \"$Counter\"}}}}\n" for i in range(10)))


@dataclass
class Cell:
    n: int
    processes: int
    procs: list[asyncio.subprocess.Process] = field(default_factory=list)
    endpoints: list[str] = field(default_factory=list)
    start_s: float = 0.0

    async def up(self, folder: Path) -> None:
        files = []
        for i in range(self.n):
            f = folder / f"dev{i}.yaml"
            f.write_text(device_file(f"Dev{i}"))
            files.append(str(f))
        per = -(-self.n // self.processes)
        t0 = time.perf_counter()
        for i in range(0, self.n, per):
            self.procs.append(await asyncio.create_subprocess_exec(
                sys.executable, "-m", "opcua_skills.cli", "serve", *files[i:i + per], "--shared", "--port", "0",
                "--state-dir", str(folder / f"state{i}"), stdout=asyncio.subprocess.PIPE,
                stderr=asyncio.subprocess.DEVNULL))
        for proc in self.procs:
            assert proc.stdout is not None
            async with asyncio.timeout(300):
                while True:
                    line = (await proc.stdout.readline()).decode()
                    if not line:
                        raise RuntimeError(f"a serve process ended (exit {await proc.wait()})")
                    if " at opc.tcp://" in line and not line.startswith(" "):
                        ep = line.split(" at ", 1)[1].strip()
                        if ep not in self.endpoints:
                            self.endpoints.append(ep)
                    if line.startswith("serving"):
                        break
        for ep in self.endpoints:
            async with Client(ep, timeout=30) as client:
                await client.nodes.objects.get_children()
        self.start_s = time.perf_counter() - t0

    def rss_mb(self) -> float:
        return self.servers_rss_mb() + rss_mb()

    def servers_rss_mb(self) -> float:
        return sum(rss_mb(p.pid) for p in self.procs)

    async def down(self) -> None:
        for p in self.procs:
            if p.returncode is None:
                p.terminate()
        for p in self.procs:
            try:
                await asyncio.wait_for(p.wait(), 30)
            except TimeoutError:
                p.kill()
                await p.wait()


@dataclass
class Figures:
    n: int
    processes: int
    start_s: float = 0.0
    rss_mb: float = 0.0
    servers_rss_mb: float = 0.0  # the serve processes' part of rss_mb (the rest is the orchestrator's)
    connections: int = 0
    monitored: int = 0
    first_tick_ms: float = 0.0
    tick_p50_ms: float = 0.0
    tick_p99_ms: float = 0.0
    tick10_p99_ms: float = 0.0
    reaction_p99_ms: float = 0.0
    false_losses: int = 0
    unsure: int = 0


async def reaction(module: Module, endpoint0: str, last: int, trials: int) -> list[float]:
    """ms from Dev0's Error set until Dev<last>.S0 is seen Stopping."""
    out = []
    skill = module.skills[f"Dev{last}.S0"]
    async with Client(endpoint0, timeout=30) as raw:
        dev_ns = await raw.get_namespace_index(device_uri("Dev0"))
        dev0 = raw.get_node(ua.NodeId("Dev0.Methods", dev_ns))
        set_error = raw.get_node(ua.NodeId("Dev0.Methods.SetError", dev_ns))
        for _ in range(trials):
            tree = ReactiveSequence("Guarded", [module.condition("Dev0.NoError"), module.skill(f"Dev{last}.S0",
                                                                                            Duration=60.0)])
            run = asyncio.create_task(module.run(tree, timeout=120, trace=False))
            async with asyncio.timeout(30):
                while skill.state is not State.EXECUTE:
                    await asyncio.sleep(0.005)
            seen = asyncio.get_running_loop().create_future()

            def on_change(change: object, seen: asyncio.Future[float] = seen) -> None:
                if (getattr(change, "key", "") == f"Dev{last}.S0" and getattr(change, "value", None) is State.STOPPING
                        and not seen.done()):
                    seen.set_result(time.perf_counter())

            off = module.monitor.listen(on_change)
            t0 = time.perf_counter()
            await dev0.call_method(set_error, ua.Variant(True, ua.VariantType.Boolean))
            out.append((await asyncio.wait_for(seen, 30) - t0) * 1000)
            off()
            await run
            await dev0.call_method(set_error, ua.Variant(False, ua.VariantType.Boolean))
            async with asyncio.timeout(30):
                while module.conditions["Dev0.NoError"].value is not True:
                    await asyncio.sleep(0.005)
    return out


def watch_links(module: Module, figures: Figures) -> None:
    def on_state(_conn: object, state: LinkState) -> None:
        if state is LinkState.LOST:
            figures.false_losses += 1
        elif state is LinkState.UNSURE:
            figures.unsure += 1

    for conn in module.connections.values():
        conn.on_state(on_state)


async def measure(n: int, processes: int, *, run_s: float, trials: int, busy_s: float,
                  stopping: list[asyncio.Task[None]] | None = None) -> Figures:
    """One cell's figures; with ``stopping``, its serve processes are left to stop in a task put there."""
    figures = Figures(n, processes)
    tmp = tempfile.mkdtemp(prefix="scale-")
    cell = Cell(n, processes)

    async def stop() -> None:
        try:
            await cell.down()
        finally:
            shutil.rmtree(tmp, ignore_errors=True)

    try:
        await cell.up(Path(tmp))
        figures.start_s = cell.start_s
        async with Module.connect(cell.endpoints, connect_timeout=120) as module:
            figures.connections = len(module.connections)
            figures.monitored = sum(len(c._watched) for c in module.connections.values())
            watch_links(module, figures)
            leaves = [module.skill(f"Dev{d}.S{s}", Duration=run_s) for d in range(n) for s in range(10)]
            result = await module.run(Parallel("All", leaves, success_threshold=-1, failure_threshold=1),
                                      timeout=run_s + 120, trace=False)
            if not result.ok:
                raise RuntimeError(f"N={n}: {result}")
            ticks = [t * 1000 for t in result.tick_durations]
            figures.first_tick_ms = ticks[0]
            figures.tick_p50_ms, figures.tick_p99_ms = pct(ticks[1:], 50), pct(ticks[1:], 99)
            figures.rss_mb, figures.servers_rss_mb = cell.rss_mb(), cell.servers_rss_mb()
            ten = [module.skill(f"Dev{n - 1}.S{s}", Duration=run_s) for s in range(10)]
            result = await module.run(Parallel("Ten", ten, success_threshold=-1, failure_threshold=1),
                                      timeout=run_s + 120, trace=False)
            figures.tick10_p99_ms = pct([t * 1000 for t in result.tick_durations[1:]], 99)
            figures.reaction_p99_ms = pct(await reaction(module, cell.endpoints[0], n - 1, trials), 99)
            if busy_s:
                figures.false_losses = figures.unsure = 0
                await beside_busy_loops(module, n, busy_s)
    finally:
        if stopping is None:
            await stop()
        else:
            stopping.append(asyncio.create_task(stop()))
    return figures


MEMORY_PROBE = """
import asyncio, gc, sys, tempfile
from pathlib import Path
sys.path.insert(0, {bench!r})
from report import rss_mb
from scale import device_file
import opcua_skills.server.host as host_module
from opcua_skills.model import load_device
from opcua_skills.server import DeviceServer, ServerHost
if {plain!r}:
    host_module.slim_node_store = lambda: None  # asyncua's own node store

async def main() -> None:
    tmp = Path(tempfile.mkdtemp())
    host = ServerHost("Devices")
    def device(i):
        (tmp / f"d{{i}}.yaml").write_text(device_file(f"Dev{{i}}"))
        return DeviceServer(load_device(tmp / f"d{{i}}.yaml"), shared=host, journal=tmp / f"j{{i}}.jsonl")
    await device(0).start()
    gc.collect()
    before = rss_mb()
    for i in range(1, {extra} + 1):
        await device(i).start()
    gc.collect()
    print((rss_mb() - before) / {extra})

asyncio.run(main())
"""


async def server_mb_per_device(plain: bool, extra: int) -> float:
    """RSS per extra device of one shared server process (devices built, no client)."""
    code = MEMORY_PROBE.format(bench=str(Path(__file__).resolve().parent), plain=plain, extra=extra)
    proc = await asyncio.create_subprocess_exec(sys.executable, "-c", code, stdout=asyncio.subprocess.PIPE,
                                                stderr=asyncio.subprocess.DEVNULL)
    out, _ = await proc.communicate()
    if proc.returncode:
        raise RuntimeError(f"memory probe failed (exit {proc.returncode})")
    return float(out.decode().split()[-1])


def load_average() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "?"


async def beside_busy_loops(module: Module, n: int, seconds: float) -> None:
    """Every device keeps running short skills for ``seconds`` beside two busy-looping processes."""
    busy = [await asyncio.create_subprocess_exec(sys.executable, "-c", "while True: pass") for _ in range(2)]
    try:
        leaves = [Repeat(module.skill(f"Dev{d}.S1", Duration=0.2), -1) for d in range(n)]
        await module.run(Parallel("Busy", leaves, success_threshold=-1, failure_threshold=1), timeout=seconds,
                         trace=False)
    finally:
        for p in busy:
            with contextlib.suppress(ProcessLookupError):
                p.kill()
            await p.wait()


async def main(quick: bool) -> None:
    logging.basicConfig(level=logging.ERROR)
    logging.getLogger("asyncua").setLevel(logging.CRITICAL)
    load_before = load_average()
    big = 3 if quick else 100
    plan = [(1, 1), (3 if quick else 10, 1), (big, 1), (big, 2)]
    plan = list(dict.fromkeys(plan))
    measured = {}
    busy_s = 1.0 if quick else 60.0
    extra = 1 if quick else 10

    def probes() -> asyncio.Future[tuple[float, float]]:
        return asyncio.gather(server_mb_per_device(False, extra), server_mb_per_device(True, extra))

    beside = probes() if quick else None  # the memory probes: beside the cells when quick, else alone after them
    stopping: list[asyncio.Task[None]] | None = [] if quick else None  # quick: a cell stops beside the next one
    for n, processes in plan:
        measured[(n, processes)] = await measure(
            n, processes, run_s=0.5 if quick else 5.0, trials=2 if quick else 30,
            busy_s=busy_s if (n, processes) == (big, 1) else 0.0, stopping=stopping)
    await asyncio.gather(*stopping or ())
    ours_mb, plain_mb = await (beside if beside is not None else probes())
    one = measured[(1, 1)]
    top = measured[(big, 1)]
    suffix = f"_n{big}"
    n1 = "the N = 1 cell, same run"
    figures = [
        figure(f"scale_rss_mb_per_device{suffix}", (top.rss_mb - one.rss_mb) / (big - 1), "MB",
               baseline=one.rss_mb, baseline_name=f"{n1} (its whole RSS)", digits=3),
        figure(f"scale_start_s{suffix}", top.start_s, "s", baseline=one.start_s, baseline_name=n1, digits=3),
        figure(f"scale_tick_p99_ms{suffix}", top.tick_p99_ms, "ms", baseline=one.tick_p99_ms, baseline_name=n1,
               digits=3),
        figure(f"scale_reaction_p99_ms{suffix}", top.reaction_p99_ms, "ms", baseline=one.reaction_p99_ms,
               baseline_name=n1, digits=3),
        figure("scale_false_losses", top.false_losses, "devices", digits=0),
        figure(f"scale_tick_p99_ms_10_running{suffix}", top.tick10_p99_ms, "ms", baseline=one.tick_p99_ms,
               baseline_name=f"{n1} (its 10 skills running)", digits=3),
        figure("scale_server_mb_per_device", ours_mb, "MB", baseline=plain_mb,
               baseline_name="asyncua's own node store, same run", digits=3),
    ]
    print(f"scale: generated cells of N devices x 10 skills, serve --shared; {machine()}, "
          f"load average {load_before} at the start, {load_average()} at the end"
          + (QUICK_NOTE if quick else ""))
    print(f"  {'N':>4} {'procs':>5} {'conns':>5} {'items':>6} {'start s':>8} {'rss MB':>8} {'servers':>8} {'orch.':>6} "
          f"{'1st tick ms':>11} "
          f"{'tick p50':>9} {'tick p99':>9} {'10 run p99':>10} {'react p99':>9} {'unsure':>6} {'lost':>5}")
    for f in measured.values():
        print(f"  {f.n:>4} {f.processes:>5} {f.connections:>5} {f.monitored:>6} {f.start_s:>8.2f} {f.rss_mb:>8.1f} "
              f"{f.servers_rss_mb:>8.1f} {f.rss_mb - f.servers_rss_mb:>6.1f} "
              f"{f.first_tick_ms:>11.1f} {f.tick_p50_ms:>9.2f} {f.tick_p99_ms:>9.2f} {f.tick10_p99_ms:>10.2f} "
              f"{f.reaction_p99_ms:>9.2f} {f.unsure:>6} {f.false_losses:>5}")
    print(f"  rss: after the N * 10 skills ran; servers: the serve processes' part of it, orch.: this process's "
          f"(the orchestrator); per extra device at N = {big}: servers "
          f"{(top.servers_rss_mb - one.servers_rss_mb) / (big - 1):.2f} MB, orchestrator "
          f"{(top.rss_mb - top.servers_rss_mb - one.rss_mb + one.servers_rss_mb) / (big - 1):.2f} MB")
    print(f"  false losses: N = {big} running short skills for {busy_s:g} s beside two busy loops")
    print(f"  one server process, RSS per extra device (1 -> {1 + extra} devices): {ours_mb:.2f} MB, "
          f"{plain_mb:.2f} MB on asyncua's own node store")
    finish("scale", figures)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a small run (smoke test)")
    asyncio.run(main(parser.parse_args().quick))
