"""What secure mode costs: a method call round trip signed and encrypted, against the same call open.

::

    python bench/secure.py            # full run (about half a minute)
    python bench/secure.py --quick    # smoke run (a few seconds)

**secure_call_ms**: the median round trip of one call of a trivial async method (added to the
Objects folder of a secure Station by this script), from an asyncua client logged in as an
Operator over Basic256Sha256 SignAndEncrypt. Baseline, in the same run and process, interleaved
round by round: the same call to the same method on an open Station (no security). Further rows,
for reading: the other two policies with SignAndEncrypt, Basic256Sha256 with Sign only, a skill
command (Count.Start + Reset, which also passes our per-call authorization) secure and open, and
a connect (secure channel, session, scrypt password check) secure and open.

Server and client share one process and loop, so a round trip includes both sides' work.
``measure_secure_call`` is also used by bench/load.py. The last line is one JSON object.
"""

from __future__ import annotations

import argparse
import asyncio
import logging
import statistics
import tempfile
import time
from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import Any

from asyncua import Client, ua
from report import emit, figure  # bench/report.py

from opcua_skills.model import load_device
from opcua_skills.security.client import secure_client
from opcua_skills.security.config import SecurityConfig
from opcua_skills.security.pki import TrustList
from opcua_skills.security.roles import Permission, Role
from opcua_skills.security.users import UserStore
from opcua_skills.server import DeviceServer

ROOT = Path(__file__).resolve().parents[1]
STATION = ROOT / "devices" / "station.yaml"
PASSWORD = "bench-operator"

for _name in ("asyncua", "asyncua.server", "asyncua.client", "asyncua.common", "opcua_skills"):
    logging.getLogger(_name).setLevel(logging.ERROR)


async def _noop(parent: ua.NodeId) -> list[ua.Variant]:
    return []


async def _add_noop(device: DeviceServer) -> ua.NodeId:
    nid = ua.NodeId("Bench.Noop", device.idx)
    node = await device.server.nodes.objects.add_method(nid, ua.QualifiedName("BenchNoop", device.idx), _noop, [], [])
    device.host.authorizer.protect_call(node.nodeid, Permission.READ)  # any user may call it
    return nid


async def _timed(fn: Callable[[], Awaitable[Any]], seconds: float) -> list[float]:
    samples: list[float] = []
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        t0 = time.perf_counter()
        await fn()
        samples.append((time.perf_counter() - t0) * 1000.0)
    return samples


class Rig:
    """An open and a secure Station in this process, and a trusted client identity."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self.server_config = SecurityConfig(secure=True, state_dir=root / "Station", trust_dir=root / "trusted",
                                            users_file=root / "users.json")
        self.open = DeviceServer(load_device(STATION))
        self.secure = DeviceServer(load_device(STATION), security=self.server_config)

    async def start(self) -> None:
        UserStore(self.server_config.users_path).add("bench", PASSWORD, Role.OPERATOR)
        await self.open.start()
        await self.secure.start()
        self.noop = {"open": await _add_noop(self.open), "secure": await _add_noop(self.secure)}
        trust = TrustList(self.server_config.trust_folder)
        trust.add(self.root / "Station" / "pki" / "own" / "cert.der")
        await secure_client(Client(self.secure.endpoint), self.client_config(), name="client")  # its certificate
        trust.add(self.root / "client" / "pki" / "own" / "cert.der")

    def client_config(self, policy: str = "Basic256Sha256", mode: str = "SignAndEncrypt") -> SecurityConfig:
        return SecurityConfig(secure=True, state_dir=self.root / "client", trust_dir=self.server_config.trust_dir,
                              user="bench", password=PASSWORD, policy=policy, mode=mode)

    async def connect(self, kind: str, policy: str = "Basic256Sha256", mode: str = "SignAndEncrypt") -> Client:
        if kind == "open":
            client = Client(self.open.endpoint)
        else:
            client = Client(self.secure.endpoint)
            await secure_client(client, self.client_config(policy, mode), name="client")
        await client.connect()
        return client

    async def stop(self) -> None:
        await self.secure.stop()
        await self.open.stop()


async def measure_secure_call(*, rounds: int, per_round_s: float) -> dict[str, Any]:
    """Medians (ms) of each row, interleaved round by round; see the module docstring."""
    with tempfile.TemporaryDirectory(prefix="bench-secure-") as tmp:
        rig = Rig(Path(tmp))
        await rig.start()
        rows: dict[str, tuple[str, str, str]] = {
            "open call": ("open", "", ""),
            "secure call Basic256Sha256 SignAndEncrypt": ("secure", "Basic256Sha256", "SignAndEncrypt"),
            "secure call Basic256Sha256 Sign": ("secure", "Basic256Sha256", "Sign"),
            "secure call Aes128Sha256RsaOaep SignAndEncrypt": ("secure", "Aes128Sha256RsaOaep", "SignAndEncrypt"),
            "secure call Aes256Sha256RsaPss SignAndEncrypt": ("secure", "Aes256Sha256RsaPss", "SignAndEncrypt"),
        }
        clients = {name: await (rig.connect(kind, policy, mode) if kind == "secure" else rig.connect("open"))
                   for name, (kind, policy, mode) in rows.items()}
        samples: dict[str, list[float]] = {name: [] for name in rows}
        samples["open skill command (Start+Reset)"] = []
        samples["secure skill command (Start+Reset)"] = []
        samples["open connect"] = []
        samples["secure connect (channel, session, scrypt)"] = []
        try:
            for _ in range(rounds):
                for name, (kind, _policy, _mode) in rows.items():
                    client, nid = clients[name], rig.noop[kind]
                    objects = client.nodes.objects
                    samples[name] += await _timed(lambda o=objects, n=nid: o.call_method(n), per_round_s)
                for kind, name in (("open", "open skill command (Start+Reset)"),
                                   ("secure", "secure skill command (Start+Reset)")):
                    client = clients["open call" if kind == "open" else "secure call Basic256Sha256 SignAndEncrypt"]
                    samples[name] += await _timed(lambda c=client: _command(c), per_round_s)
                for kind, name in (("open", "open connect"), ("secure", "secure connect (channel, session, scrypt)")):
                    t0 = time.perf_counter()
                    client = await rig.connect(kind)
                    samples[name].append((time.perf_counter() - t0) * 1000.0)
                    await client.disconnect()
        finally:
            for client in clients.values():
                await client.disconnect()
            await rig.stop()
    return {name: {"median_ms": statistics.median(v), "n": len(v)} for name, v in samples.items()}


async def _command(client: Client) -> None:
    """Count.Start, then Reset as soon as the skill has completed (a refused Reset is retried)."""
    didx = await _ns(client, "urn:opcua-skills:Station")
    start, reset = ua.NodeId("Station.Skills.Count.Start", didx), ua.NodeId("Station.Skills.Count.Reset", didx)
    node = client.get_node(ua.NodeId("Station.Skills.Count", didx))
    await node.call_method(start)
    for _ in range(1000):  # a zero-duration skill completes within a few loop turns
        try:
            await node.call_method(reset)
            return
        except ua.uaerrors.BadInvalidState:
            await asyncio.sleep(0)
    raise RuntimeError("Count never completed")


_NS_CACHE: dict[tuple[int, str], int] = {}


async def _ns(client: Client, uri: str) -> int:
    key = (id(client), uri)
    if key not in _NS_CACHE:
        _NS_CACHE[key] = await client.get_namespace_index(uri)
    return _NS_CACHE[key]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="smoke run")
    args = parser.parse_args(argv)
    rounds, per_round = (2, 0.2) if args.quick else (8, 1.0)
    rows = asyncio.run(measure_secure_call(rounds=rounds, per_round_s=per_round))
    print(f"secure bench{' (quick)' if args.quick else ''}: {rounds} interleaved rounds, medians")
    print(f"{'measure':<50}{'ms/op':>9}{'n':>8}")
    for name, row in rows.items():
        print(f"{name:<50}{row['median_ms']:>9.3f}{row['n']:>8}")
    secure, open_ = rows["secure call Basic256Sha256 SignAndEncrypt"]["median_ms"], rows["open call"]["median_ms"]
    print(f"ratio: a signed and encrypted call costs {secure / open_:.2f}x an open one")
    figures = [figure("secure_call_ms", secure, "ms", baseline=open_, baseline_name="the same call without security")]
    emit("secure", figures)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
