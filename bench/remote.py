#!/usr/bin/env python3
"""Benchmark: the module orchestrator over OPC UA on loopback (issue 4).

(a) reaction_p50_ms / reaction_p99_ms: a condition flips on device A (its Error variable is set
    in A's device state), measured until the running skill on device B is in Stopping at B's
    server (B's transition listener); the tree is ReactiveSequence(A.NoError, B.Move). A and B
    are servers in this process (real TCP on 127.0.0.1), so both clocks are the same.
(b) remote_start_ms: the RemoteSkill's first tick until it has seen the skill running (Start
    call + the state notification); remote_complete_ms: the server entering Completed until
    the leaf's tick returns SUCCESS. Baseline for both: a raw asyncua ``call_method`` round trip
    of the same Start method from a plain asyncua Client, in the same run.
(c) scale_tick_p99_ms_n<N>: one orchestrator, N device servers (subprocesses, 10 skills each),
    all N*10 skills started at once under one Parallel and ticked until all complete: tick p99;
    CPU per tick (the orchestrator's process time / ticks) and its memory (RSS) in the table.

Prints a table, then as its LAST line one JSON object (README: Benchmarks).
``--quick`` is a small run (a smoke test, not a measurement).
"""

from __future__ import annotations

import argparse
import asyncio
import logging
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from asyncua import Client, ua  # noqa: E402
from report import QUICK_NOTE, figure, finish, machine, pct, rss_mb  # bench/report.py

from opcua_skills.bt import Parallel, ReactiveSequence  # noqa: E402
from opcua_skills.client import Module  # noqa: E402
from opcua_skills.model import load_device  # noqa: E402
from opcua_skills.server import DeviceServer  # noqa: E402
from opcua_skills.statemachine import Command, State  # noqa: E402

DEVICES = Path(__file__).resolve().parent.parent / "opcua_skills" / "devices"


async def wait_state(device: DeviceServer, skill: str, *states: State, timeout: float = 10) -> None:
    rt = device.skills[skill]
    async with asyncio.timeout(timeout):
        while rt.state not in states:
            await asyncio.sleep(0.001)


async def to_idle(device: DeviceServer, skill: str) -> None:
    rt = device.skills[skill]
    async with asyncio.timeout(10):
        while rt.state is not State.IDLE:
            if rt.state.is_final:
                await rt.command(Command.RESET)
            await asyncio.sleep(0.002)


async def reaction_and_overhead(trials: int) -> dict[str, Any]:
    spec_a = load_device(DEVICES / "station.yaml")
    spec_b = load_device(DEVICES / "station.yaml", text=(DEVICES / "station.yaml").read_text().replace(
        "device: Station", "device: Other"))
    out: dict[str, Any] = {}
    async with DeviceServer(spec_a) as a, DeviceServer(spec_b) as b:
        async with Module.connect([a.endpoint, b.endpoint]) as module:
            stopping: list[float] = []

            def listener(skill: Any, transition: Any) -> None:
                if skill.name == "Move" and transition.target is State.STOPPING:
                    stopping.append(time.perf_counter())

            b.transition_listeners.append(listener)
            reaction: list[float] = []
            for i in range(trials):
                a.state.set("Error", False)
                await to_idle(b, "Move")
                async with asyncio.timeout(10):
                    while module.conditions["Station.NoError"].value is not True or \
                            module.skills["Other.Move"].state is not State.IDLE:
                        await asyncio.sleep(0.001)
                tree = ReactiveSequence("React", [module.condition("Station.NoError"),
                                                  module.skill("Other.Move", Target=float(10 + i % 50), Duration=60.0)])
                run = asyncio.create_task(module.run(tree, timeout=30, trace=False))
                async with asyncio.timeout(10):
                    while b.skills["Move"].state is not State.EXECUTE and not run.done():
                        await asyncio.sleep(0.001)
                if run.done():
                    continue  # did not start (a stale value); not a trial
                await asyncio.sleep(0.002)
                stopping.clear()
                t0 = time.perf_counter()
                a.state.set("Error", True)
                await run
                if stopping:
                    reaction.append((stopping[0] - t0) * 1000)
            a.state.set("Error", False)
            b.transition_listeners.remove(listener)
            out["reaction"] = reaction

            # (b) overhead of the leaf vs a raw asyncua call round trip, interleaved
            completed: list[float] = []

            def on_completed(skill: Any, transition: Any) -> None:
                if skill.name == "Count" and transition.target is State.COMPLETED:
                    completed.append(time.perf_counter())

            b.transition_listeners.append(on_completed)
            starts: list[float] = []
            completes: list[float] = []
            raw: list[float] = []
            rt = b.skills["Count"]
            async with Client(b.endpoint) as raw_client:
                root = raw_client.get_node(rt.nodes.root)
                start = raw_client.get_node(rt.nodes.methods["Start"])
                for _ in range(trials):
                    await to_idle(b, "Count")
                    async with asyncio.timeout(10):
                        while module.skills["Other.Count"].state is not State.IDLE:
                            await asyncio.sleep(0.001)
                    t = time.perf_counter()
                    await root.call_method(start, ua.Variant(0.02, ua.VariantType.Double))
                    raw.append((time.perf_counter() - t) * 1000)
                    await wait_state(b, "Count", State.COMPLETED)
                    await to_idle(b, "Count")
                    await asyncio.sleep(0.003)
                    leaf = module.skill("Other.Count", Duration=0.02)
                    completed.clear()
                    result = await module.run(leaf, timeout=10, trace=False)
                    if result.ok and "running_seen" in leaf.stamps and completed:
                        starts.append((leaf.stamps["running_seen"] - leaf.stamps["ticked"]) * 1000)
                        completes.append((leaf.stamps["done"] - completed[0]) * 1000)
            b.transition_listeners.remove(on_completed)
            out.update(starts=starts, completes=completes, raw=raw)
    return out


SCALE_SKILL = """  S{i}:
    parameters:
      Duration: {{type: Double, unit: s, min: 0.0, max: 60.0, default: 0.0}}
    results: {{Count: {{type: Int32}}}}
"""


def scale_device(name: str) -> str:
    skills = "".join(SCALE_SKILL.format(i=i) for i in range(10))
    return (f"device: {name}\ndriver: testdouble\nstate:\n  Counter: {{type: Int32}}\nskills:\n{skills}"
            "options:\n  skills:\n" + "".join(f"    S{i}: {{results: {{Count: \"$Counter\"}}}}\n" for i in range(10)))


async def start_servers(files: list[Path], per_process: int = 5) -> tuple[list[asyncio.subprocess.Process], list[str]]:
    procs = []
    endpoints: list[str] = []
    for i in range(0, len(files), per_process):
        chunk = [str(f) for f in files[i:i + per_process]]
        proc = await asyncio.create_subprocess_exec(
            sys.executable, "-m", "opcua_skills.cli", "serve", *chunk, "--port", "0",
            stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.DEVNULL)
        procs.append(proc)
    for proc in procs:
        assert proc.stdout is not None
        async with asyncio.timeout(120):
            while True:
                line = (await proc.stdout.readline()).decode()
                if not line:
                    raise RuntimeError("a device server process ended")
                if " at opc.tcp://" in line and not line.startswith(" "):
                    endpoints.append(line.split(" at ", 1)[1].strip())
                if line.startswith("serving"):
                    break
    return procs, endpoints


async def stop_servers(procs: list[asyncio.subprocess.Process]) -> None:
    for p in procs:
        if p.returncode is None:
            p.terminate()
    for p in procs:
        try:
            await asyncio.wait_for(p.wait(), 15)
        except TimeoutError:
            p.kill()
            await p.wait()


async def scale(n: int, rounds: int, duration: float) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        files = []
        for i in range(n):
            f = Path(tmp) / f"dev{i}.yaml"
            f.write_text(scale_device(f"Dev{i}"))
            files.append(f)
        procs, endpoints = await start_servers(files)
        try:
            async with Module.connect(endpoints, connect_timeout=30) as module:
                ticks: list[float] = []
                cpu = 0.0
                count = 0
                for _ in range(rounds):
                    leaves = [module.skill(f"Dev{d}.S{s}", Duration=duration) for d in range(n) for s in range(10)]
                    tree = Parallel("All", leaves, success_threshold=-1, failure_threshold=1)
                    c0 = time.process_time()
                    result = await module.run(tree, timeout=60, trace=False)
                    cpu += time.process_time() - c0
                    if not result.ok:
                        raise RuntimeError(f"scale N={n}: {result}")
                    ticks += result.tick_durations
                    count += result.ticks
                return {"tick_p99_ms": pct(ticks, 99) * 1000, "tick_p50_ms": pct(ticks, 50) * 1000,
                        "cpu_per_tick_ms": cpu / max(count, 1) * 1000, "ticks": count, "rss_mb": rss_mb()}
        finally:
            await stop_servers(procs)


async def main(quick: bool) -> None:
    logging.basicConfig(level=logging.ERROR)
    for name in ("asyncua",):
        logging.getLogger(name).setLevel(logging.CRITICAL)
    trials = 20 if quick else 250
    ns = (1, 2) if quick else (1, 5, 10, 20)
    ro = await reaction_and_overhead(trials)
    scaled = {n: await scale(n, 1 if quick else 3, 0.3 if quick else 1.0) for n in ns}
    raw_p50 = statistics.median(ro["raw"])
    raw = "raw asyncua call_method round trip"
    figures = [
        figure("reaction_p50_ms", pct(ro["reaction"], 50), "ms", digits=3),
        figure("reaction_p99_ms", pct(ro["reaction"], 99), "ms", digits=3),
        figure("remote_start_ms", statistics.median(ro["starts"]), "ms", baseline=raw_p50, baseline_name=raw, digits=3),
        figure("remote_complete_ms", statistics.median(ro["completes"]), "ms", baseline=raw_p50, baseline_name=raw,
               digits=3),
    ]
    figures += [figure(f"scale_tick_p99_ms_n{n}", s["tick_p99_ms"], "ms", digits=3) for n, s in scaled.items()]
    print(f"remote orchestration on loopback; {machine()}"
          + (QUICK_NOTE if quick else ""))
    print(f"  (a) reaction A.NoError flips -> B.Move Stopping at B, {len(ro['reaction'])} trials: "
          f"p50 {pct(ro['reaction'], 50):.2f} ms, p99 {pct(ro['reaction'], 99):.2f} ms")
    print(f"  (b) RemoteSkill first tick -> running seen: p50 {statistics.median(ro['starts']):.2f} ms; "
          f"Completed at server -> SUCCESS: p50 {statistics.median(ro['completes']):.2f} ms; "
          f"raw call_method round trip p50 {raw_p50:.2f} ms ({len(ro['raw'])} trials)")
    print(f"  (c) {'N':>3} {'skills':>6} {'tick p50 ms':>11} {'tick p99 ms':>11} {'cpu/tick ms':>11} "
          f"{'ticks':>6} {'rss MB':>7}")
    for n, s in scaled.items():
        print(f"      {n:>3} {n * 10:>6} {s['tick_p50_ms']:>11.3f} {s['tick_p99_ms']:>11.3f} "
              f"{s['cpu_per_tick_ms']:>11.3f} {int(s['ticks']):>6} {s['rss_mb']:>7.1f}")
    finish("remote", figures)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a small run (smoke test)")
    asyncio.run(main(parser.parse_args().quick))
