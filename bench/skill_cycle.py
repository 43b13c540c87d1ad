"""A skill cycle against asyncua's floor for the same calls and notifications, and RSS per device.

::

    python bench/skill_cycle.py            # full run (about a minute and a half)
    python bench/skill_cycle.py --quick    # smoke run (a few seconds)

The server runs in its own process (``--serve``): one Station DeviceServer, journal on (in a
fresh state directory under the home directory, so every Completed is fsync'ed on that disk),
plus two baselines this script adds to the same server. The client (this process) drives three things in
interleaved rounds, so that machine noise hits all alike:

- **skill_cycle_ms**: one full cycle of a zero-duration skill (Station's ``Count``, Duration 0):
  call ``Start`` and wait until the subscription on ``StateCur`` reports Completed (131072),
  call ``Reset`` and wait for Idle (16). Baseline: **the asyncua floor** - two trivial methods
  that write a monitored UInt32 through the same six states (Start writes the first and leaves
  the rest to a task, like a skill; Reset writes both), no skill logic, cycled the same way from
  a second session on the same server: what asyncua itself costs for the same two calls and six
  notifications. Target: at most 1.5 floors.
- **raw_call_ms**: a raw asyncua method call round trip to a trivial async method.
- **skill_cycle_no_fsync_ms**: the skill cycle less the time the server spent in ``fsync`` during
  it (the server process times every ``os.fsync`` call, wall and thread CPU; a bench method reads
  the totals between blocks): the cycle's CPU-bound part, journal written on the same disk but its
  wait for the disk left out. Baseline: the floor.
- a row for reading the figures: the same cycle on a second Station in the same process with
  no journal, so that the journal's share (its fsync at Completed, on this disk) shows apart.
- **server_cpu_ms_per_cycle**: the server process's CPU time (user + system, ``/proc/<pid>/stat``)
  per skill cycle, against the same per floor cycle.

Subscriptions are created with explicit parameters (publishing interval 0, so the server
publishes each change at once; sampling interval 0); nothing is polled.

**rss_mb_per_device**: a fresh child process (``--rss-child``) imports everything and starts one
warm-up DeviceServer (module imports and caches would otherwise be charged to the first device),
reads ``VmRSS`` from ``/proc/self/status``, starts N more Station DeviceServers (each its own
asyncua server and port), collects garbage, reads ``VmRSS`` again; the figure is the growth
divided by N.

The last line of the output is one JSON object (README: Benchmarks).
"""

from __future__ import annotations

import argparse
import asyncio
import gc
import json
import logging
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from asyncua import Client, ua
from report import emit, figure  # bench/report.py

from opcua_skills.model import load_device
from opcua_skills.server import DeviceServer

ROOT = Path(__file__).resolve().parents[1]
STATION = ROOT / "devices" / "station.yaml"
IDLE, COMPLETED = 16, 131072
TARGET_RATIO = 1.5

for _name in ("asyncua", "asyncua.server", "asyncua.client", "asyncua.common", "opcua_skills"):
    logging.getLogger(_name).setLevel(logging.ERROR)


class StateWatch:
    """StateCur notifications, read from the subscription's own queue (asyncua's iterator mode).

    The iterator mode costs the client less than a handler (asyncua schedules one task per
    notification for a handler), so the cycle figure is the server's cost, not the client's.
    """

    def __init__(self, sub: Any = None) -> None:
        self.sub = sub
        self.values: list[int] = []

    async def wait_for(self, value: int, start: int, timeout: float = 10.0) -> None:
        """Wait until ``value`` appears among the notifications from index ``start`` on."""
        async with asyncio.timeout(timeout):
            while value not in self.values[start:]:
                event = await self.sub.__anext__()
                if getattr(event, "value", None) is not None:
                    self.values.append(int(event.value))


def subscription_parameters() -> ua.CreateSubscriptionParameters:
    params = ua.CreateSubscriptionParameters()
    params.RequestedPublishingInterval = 0  # publish every change at once
    params.RequestedLifetimeCount = 10000
    params.RequestedMaxKeepAliveCount = 1000
    params.MaxNotificationsPerPublish = 0  # no limit
    params.PublishingEnabled = True
    params.Priority = 0
    return params


async def noop(parent: ua.NodeId) -> list[ua.Variant]:
    return []


class FsyncMeter:
    """Times every ``os.fsync`` of this process (wall and the calling thread's CPU), on any thread."""

    def __init__(self) -> None:
        self.count, self.wall_s, self.cpu_s = 0, 0.0, 0.0

    def install(self) -> None:
        real = os.fsync

        def fsync(fd: int) -> None:
            t, c = time.perf_counter(), time.thread_time()
            try:
                real(fd)
            finally:
                self.count += 1
                self.wall_s += time.perf_counter() - t
                self.cpu_s += time.thread_time() - c

        os.fsync = fsync

    async def totals(self, parent: ua.NodeId) -> list[ua.Variant]:
        """The bench method: [count, wall seconds, CPU seconds] so far."""
        return [ua.Variant(self.count, ua.VariantType.UInt32), ua.Variant(self.wall_s, ua.VariantType.Double),
                ua.Variant(self.cpu_s, ua.VariantType.Double)]


async def add_baseline_method(device: DeviceServer) -> ua.NodeId:
    """A trivial async method on the server's Objects folder: the raw asyncua call baseline."""
    nid = ua.NodeId("Bench.Noop", device.idx)
    await device.server.nodes.objects.add_method(nid, ua.QualifiedName("BenchNoop", device.idx), noop, [], [])
    return nid


FLOOR_START = (8, 64, 65536, 131072)  # Starting, Execute, Completing, Completed
FLOOR_RESET = (32768, 16)  # Resetting, Idle


async def add_floor_skill(device: DeviceServer) -> tuple[ua.NodeId, ua.NodeId, ua.NodeId]:
    """No skill logic at all: two trivial methods writing a monitored UInt32 through the same
    six states as a cycle (Start writes the first and leaves the rest to a task, like a skill;
    Reset writes both). What asyncua itself costs for the same calls and notifications."""
    server, idx = device.server, device.idx
    objects = server.nodes.objects
    var = await objects.add_variable(ua.NodeId("Bench.FloorState", idx), ua.QualifiedName("BenchFloorState", idx),
                                     ua.Variant(IDLE, ua.VariantType.UInt32))
    tasks: set[asyncio.Task[None]] = set()

    async def write(values: tuple[int, ...]) -> None:
        for v in values:
            await server.write_attribute_value(var.nodeid, ua.DataValue(ua.Variant(v, ua.VariantType.UInt32)))
            await asyncio.sleep(0)

    async def start(parent: ua.NodeId) -> list[ua.Variant]:
        await write(FLOOR_START[:1])
        task = asyncio.create_task(write(FLOOR_START[1:]))
        tasks.add(task)
        task.add_done_callback(tasks.discard)
        return []

    async def reset(parent: ua.NodeId) -> list[ua.Variant]:
        await write(FLOOR_RESET)
        return []

    m_start = await objects.add_method(ua.NodeId("Bench.FloorStart", idx), ua.QualifiedName("BenchFloorStart", idx),
                                       start, [], [])
    m_reset = await objects.add_method(ua.NodeId("Bench.FloorReset", idx), ua.QualifiedName("BenchFloorReset", idx),
                                       reset, [], [])
    return var.nodeid, m_start.nodeid, m_reset.nodeid


class Cycler:
    """One client session: Start, wait for Completed, Reset, wait for Idle, by subscription."""

    def __init__(self, client: Client, parent: ua.NodeId, start: ua.NodeId, reset: ua.NodeId,
                 state: ua.NodeId) -> None:
        self.client = client
        self.parent = client.get_node(parent)
        self.start, self.reset, self.state = start, reset, state
        self.sub: Any = None
        self.watch: StateWatch | None = None

    async def open(self) -> None:
        self.sub = await self.client.create_subscription(subscription_parameters())
        self.watch = StateWatch(self.sub)
        await self.sub.subscribe_data_change(self.client.get_node(self.state), sampling_interval=0, queuesize=100)
        await self.watch.wait_for(IDLE, 0)

    async def cycle(self) -> None:
        watch = self.watch
        assert watch is not None
        mark = len(watch.values)
        await self.parent.call_method(self.start)
        await watch.wait_for(COMPLETED, mark)
        mark = len(watch.values)
        await self.parent.call_method(self.reset)
        await watch.wait_for(IDLE, mark)

    async def close(self) -> None:
        await self.sub.delete()


CLOCK_TICKS = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid: int) -> float:
    """User plus system CPU time of a process so far."""
    fields = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()
    return (int(fields[11]) + int(fields[12])) / CLOCK_TICKS


async def serve(state_dir: str) -> None:
    """The server process: Station (journal in ``state_dir``) plus the two baselines, and the same
    Station without a journal on a second server; prints their NodeIds, serves until stdin closes."""
    spec = load_device(STATION)
    meter = FsyncMeter()
    meter.install()
    async with DeviceServer(spec, journal=Path(state_dir) / "journal.jsonl") as device, \
            DeviceServer(load_device(STATION), journal=None) as unjournalled:
        noop_id = await add_baseline_method(device)
        fsync_id = ua.NodeId("Bench.FsyncTotals", device.idx)
        await device.server.nodes.objects.add_method(fsync_id, ua.QualifiedName("BenchFsyncTotals", device.idx),
                                                     meter.totals, [], [ua.VariantType.UInt32, ua.VariantType.Double,
                                                                        ua.VariantType.Double])
        floor_state, floor_start, floor_reset = await add_floor_skill(device)
        n, u = device.skills["Count"].nodes, unjournalled.skills["Count"].nodes
        ids = {"endpoint": device.endpoint, "noop": noop_id, "fsync": fsync_id, "floor_state": floor_state, "floor_start": floor_start,
               "floor_reset": floor_reset, "root": n.root, "start": n.methods["Start"], "reset": n.methods["Reset"],
               "state_cur": n.state_cur, "bare_endpoint": unjournalled.endpoint, "bare_root": u.root,
               "bare_start": u.methods["Start"], "bare_reset": u.methods["Reset"], "bare_state_cur": u.state_cur}
        print(json.dumps({k: v if isinstance(v, str) else v.to_string() for k, v in ids.items()}), flush=True)
        await asyncio.get_running_loop().run_in_executor(None, sys.stdin.read)


async def measure_cycles(server_pid: int, ids: dict[str, str], *, rounds: int, per_round_s: float) -> dict[str, Any]:
    nid = {k: ua.NodeId.from_string(v) for k, v in ids.items() if not k.endswith("endpoint")}
    async with Client(ids["endpoint"], timeout=10) as client, Client(ids["endpoint"], timeout=10) as floor_client, \
            Client(ids["bare_endpoint"], timeout=10) as bare_client:
        objects = client.nodes.objects
        noop_node = client.get_node(nid["noop"])
        ours = Cycler(client, nid["root"], nid["start"], nid["reset"], nid["state_cur"])
        floor = Cycler(floor_client, objects.nodeid, nid["floor_start"], nid["floor_reset"], nid["floor_state"])
        bare = Cycler(bare_client, nid["bare_root"], nid["bare_start"], nid["bare_reset"], nid["bare_state_cur"])
        for cycler in (ours, floor, bare):
            await cycler.open()

        fsync_node = client.get_node(nid["fsync"])

        async def call() -> None:
            await objects.call_method(noop_node)

        async def fsync_totals() -> tuple[int, float, float]:
            count, wall, cpu = await objects.call_method(fsync_node)
            return int(count), float(wall), float(cpu)

        async def block(fn: Any) -> tuple[float, int, float, tuple[int, float, float]]:
            before = await fsync_totals()
            n, cpu0, t0 = 0, cpu_seconds(server_pid), time.perf_counter()
            while (elapsed := time.perf_counter() - t0) < per_round_s:
                await fn()
                n += 1
            used = cpu_seconds(server_pid) - cpu0
            after = await fsync_totals()
            return elapsed / n, n, used, tuple(a - b for a, b in zip(after, before, strict=True))  # type: ignore[return-value]

        for _ in range(20):  # warm-up
            await ours.cycle()
            await floor.cycle()
            await bare.cycle()
            await call()
        per_op: dict[str, list[float]] = {"raw": [], "cycle": [], "floor": [], "bare": [], "nofsync": []}
        count = dict.fromkeys(per_op, 0)
        cpu = dict.fromkeys(per_op, 0.0)
        fsyncs, fsync_wall, fsync_cpu = 0, 0.0, 0.0
        for _ in range(rounds):
            for key, fn in (("raw", call), ("cycle", ours.cycle), ("floor", floor.cycle), ("bare", bare.cycle)):
                per, n, used, (f_n, f_wall, f_cpu) = await block(fn)
                per_op[key].append(per * 1e3)
                count[key] += n
                cpu[key] += used
                if key == "cycle":  # the same block less its fsync time: the cycle's CPU-bound part
                    fsyncs, fsync_wall, fsync_cpu = fsyncs + f_n, fsync_wall + f_wall, fsync_cpu + f_cpu
                    per_op["nofsync"].append((per - f_wall / n) * 1e3)
                    count["nofsync"] += n
                    cpu["nofsync"] += used - f_cpu
        for cycler in (ours, floor, bare):
            await cycler.close()
    out: dict[str, Any] = {"rounds": rounds}
    for key, values in per_op.items():
        out[f"{key}_ms"] = statistics.median(values)
        out[f"{key}_n"] = count[key]
        out[f"{key}_spread"] = (min(values), max(values))
        out[f"{key}_cpu_ms"] = cpu[key] / count[key] * 1e3
    out["fsyncs_per_cycle"] = fsyncs / count["cycle"]
    out["fsync_ms_per_cycle"] = fsync_wall / count["cycle"] * 1e3
    out["fsync_cpu_ms_per_cycle"] = fsync_cpu / count["cycle"] * 1e3
    return out


def vm_rss_kb() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise RuntimeError("no VmRSS in /proc/self/status")


async def rss_child(n: int) -> dict[str, Any]:
    spec = load_device(STATION)
    warm = DeviceServer(spec, journal=None)
    await warm.start()
    devices = []
    try:
        gc.collect()
        await asyncio.sleep(0.2)
        before = vm_rss_kb()
        for _ in range(n):
            d = DeviceServer(load_device(STATION), journal=None)
            await d.start()
            devices.append(d)
        gc.collect()
        await asyncio.sleep(0.2)
        after = vm_rss_kb()
    finally:
        for d in reversed(devices):
            await d.stop()
        await warm.stop()
    return {"devices": n, "rss_before_kb": before, "rss_after_kb": after,
            "mb_per_device": (after - before) / 1024 / n}


def measure_rss(n: int) -> dict[str, Any]:
    proc = subprocess.run([sys.executable, __file__, "--rss-child", str(n)], capture_output=True, text=True,
                          timeout=300, cwd=ROOT)
    if proc.returncode != 0:
        raise RuntimeError(f"rss child failed: {proc.stderr}")
    result: dict[str, Any] = json.loads(proc.stdout.strip().splitlines()[-1])
    return result


def run(quick: bool) -> dict[str, Any]:
    """Start the server process, measure from this one, stop it."""
    with tempfile.TemporaryDirectory(dir=Path.home()) as state:  # the home's disk: fsync as a device's journal
        proc = subprocess.Popen([sys.executable, __file__, "--serve", state], stdin=subprocess.PIPE,
                                stdout=subprocess.PIPE, text=True, cwd=ROOT)
        try:
            assert proc.stdout is not None and proc.stdin is not None
            ids = json.loads(proc.stdout.readline())
            return asyncio.run(measure_cycles(proc.pid, ids, rounds=3 if quick else 10,
                                              per_round_s=0.3 if quick else 2.0))
        finally:
            if proc.stdin is not None:
                proc.stdin.close()
            proc.wait(timeout=30)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="a small run for the smoke test")
    parser.add_argument("--devices", type=int, default=None, help="devices for the RSS figure (default 5, quick 2)")
    parser.add_argument("--rss-child", type=int, metavar="N", help=argparse.SUPPRESS)
    parser.add_argument("--serve", metavar="STATE_DIR", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.serve:
        asyncio.run(serve(args.serve))
        return 0
    if args.rss_child:
        print(json.dumps(asyncio.run(rss_child(args.rss_child))))
        return 0

    n_devices = args.devices or (2 if args.quick else 5)
    cyc = run(args.quick)
    rss = measure_rss(n_devices)
    ratio = cyc["cycle_ms"] / cyc["floor_ms"]
    print(f"skill_cycle bench ({'quick' if args.quick else 'full'}): Station.Count, Duration 0, server in its own "
          f"process, one client per row, {cyc['rounds']} interleaved rounds, medians")
    print(f"{'measure':34} {'ms/op':>9} {'ops/s':>9} {'n':>7}  {'server CPU ms/op':>16}  spread (ms)")
    for key, label in (("cycle", "skill cycle (Start..Idle)"), ("nofsync", "the skill cycle less its fsync time"),
                       ("bare", "the same cycle, no journal"),
                       ("floor", "asyncua floor (2 calls, 6 notifs)"), ("raw", "raw asyncua call (round trip)")):
        print(f"{label:34} {cyc[key + '_ms']:9.3f} {1e3 / cyc[key + '_ms']:9.1f} {cyc[key + '_n']:7d}  "
              f"{cyc[key + '_cpu_ms']:16.3f}  {cyc[key + '_spread'][0]:.3f}..{cyc[key + '_spread'][1]:.3f}")
    verdict = "met" if ratio <= TARGET_RATIO else "MISSED"
    print(f"one skill cycle = {ratio:.2f} asyncua floors (target <= {TARGET_RATIO:g}: {verdict}), "
          f"{cyc['cycle_ms'] / cyc['raw_ms']:.1f} raw calls; server CPU per cycle "
          f"{cyc['cycle_cpu_ms'] / cyc['floor_cpu_ms']:.2f} floors; without the journal (its fsync at Completed) "
          f"{cyc['bare_ms'] / cyc['floor_ms']:.2f} floors, CPU {cyc['bare_cpu_ms'] / cyc['floor_cpu_ms']:.2f}")
    print(f"fsync: {cyc['fsyncs_per_cycle']:.2f} per skill cycle, {cyc['fsync_ms_per_cycle']:.3f} ms of the cycle "
          f"({cyc['fsync_cpu_ms_per_cycle']:.3f} ms CPU); the cycle less its fsync time = "
          f"{cyc['nofsync_ms'] / cyc['floor_ms']:.2f} floors, CPU {cyc['nofsync_cpu_ms'] / cyc['floor_cpu_ms']:.2f}")
    print(f"server RSS: {rss['mb_per_device']:.2f} MB per device (VmRSS {rss['rss_before_kb']} -> "
          f"{rss['rss_after_kb']} kB for {rss['devices']} more Station DeviceServers in a fresh process, "
          f"after one warm-up device)")
    emit("skill_cycle", [
        figure("skill_cycle_ms", cyc["cycle_ms"], "ms", baseline=cyc["floor_ms"], baseline_name="asyncua floor"),
        figure("skill_cycle_no_fsync_ms", cyc["nofsync_ms"], "ms", baseline=cyc["floor_ms"],
               baseline_name="asyncua floor"),
        figure("raw_call_ms", cyc["raw_ms"], "ms"),
        figure("server_cpu_ms_per_cycle", cyc["cycle_cpu_ms"], "ms", baseline=cyc["floor_cpu_ms"],
               baseline_name="asyncua floor"),
        figure("rss_mb_per_device", rss["mb_per_device"], "MB", digits=2),
    ])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
