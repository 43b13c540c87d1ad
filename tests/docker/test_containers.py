"""The cell in real containers: the image built once, the generated compose files brought up with
docker-compose, the task run to its goals (read back over OPC UA from the host through the published
ports), secure mode provisioned, a device killed mid-skill, and nothing left after ``down``.

These need a container engine (Docker, or podman serving the Docker API) at $DOCKER_HOST; without one
they skip with a loud reason, and fail under CI, where .ci/run starts one.
"""

from __future__ import annotations

import asyncio
import contextlib
import hashlib
import json
import os
import signal
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from asyncua import Client, ua
from container_rig import ROOT, Cell, engine_or_skip

from opcua_skills.containers.command import compose_text
from opcua_skills.containers.compose import ORCHESTRATOR, service_name
from opcua_skills.model import load_cell
from opcua_skills.security.client import secure_client
from opcua_skills.security.config import SecurityConfig
from opcua_skills.security.pki import ensure_certificate
from opcua_skills.server.host import free_port

pytestmark = pytest.mark.timeout(600)

CELL = ROOT / "devices" / "cell.yaml"
OPERATOR_VALUE = "0.6"
EXECUTE = 64


IMAGE = f"opcua-skills:test-{hashlib.sha1(str(ROOT).encode()).hexdigest()[:8]}"
"""This checkout's image: builds of other checkouts on the machine do not replace it (they share layers)."""


@pytest.fixture(scope="module")
def compose_exe(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """docker-compose, once the image is built (once: every service shares it; cached layers are reused)."""
    exe = engine_or_skip()
    Cell(exe, generated(CELL, tmp_path_factory.mktemp("build"), secure=False)).run("build", timeout=900)
    yield exe


def free_ports(cell_file: Path) -> dict[str, str]:
    """<DEVICE>_PORT for every device of the cell: a free host port each (never the cell file's)."""
    _cell, specs = load_cell(cell_file)
    return {f"{s.device.upper()}_PORT": str(free_port()) for s in specs}


def generated(cell_file: Path, folder: Path, *, secure: bool, processes: int | None = None) -> Path:
    """The compose file of ``cell_file`` in ``folder``, running this checkout's image."""
    text, _ = compose_text(cell_file, secure, folder, IMAGE, processes)
    file = folder / "compose.yaml"
    file.write_text(text)
    return file


def goal_reads(cell_file: Path, ports: dict[str, str]) -> dict[str, tuple[str, str, str]]:
    """Each goal predicate of the cell -> (host endpoint, device, condition) that shows it."""
    cell, specs = load_cell(cell_file)
    where = {}
    for goal in cell.task.goals:
        for spec in specs:
            for cond in spec.conditions:
                if spec.predicate(cond) == goal:
                    where[goal] = (f"opc.tcp://127.0.0.1:{ports[f'{spec.device.upper()}_PORT']}/", spec.device, cond)
    assert set(where) == set(cell.task.goals), "every goal is some device's condition"
    return where


async def watch_goals(where: dict[str, tuple[str, str, str]], security: SecurityConfig,
                      done: asyncio.Event, seen: list[dict[str, bool]]) -> None:
    """Read every goal's condition from the host until ``done``; append each complete reading to ``seen``.

    In secure mode, once the servers answer, an anonymous unsecured session must be refused by each.
    """
    clients: dict[str, Client] = {}
    probed = not security.secure
    try:
        while not done.is_set():
            try:
                reading = {}
                for goal, (endpoint, device, cond) in where.items():
                    if endpoint not in clients:
                        client = Client(endpoint, timeout=3)
                        if security.secure:
                            await secure_client(client, security, name="tester")
                        await client.connect()
                        clients[endpoint] = client
                    client = clients[endpoint]
                    idx = await client.get_namespace_index(f"urn:opcua-skills:{device}")
                    reading[goal] = bool(await client.get_node(ua.NodeId(f"{device}.Conditions.{cond}", idx)).read_value())
                seen.append(reading)
                if not probed:
                    probed = True
                    for endpoint in {e for e, _, _ in where.values()}:
                        await assert_refused_unsecured(endpoint)
            except (TimeoutError, OSError, ua.UaError):
                await disconnect(clients)
            await asyncio.sleep(0.3)
    finally:
        await disconnect(clients)


async def assert_refused_unsecured(endpoint: str) -> None:
    with pytest.raises(Exception) as refused:  # noqa: B017 - asyncua refuses with several error types
        async with Client(endpoint, timeout=3) as client:
            await client.get_namespace_array()
    assert not isinstance(refused.value, AssertionError)


async def disconnect(clients: dict[str, Client]) -> None:
    for client in clients.values():
        with contextlib.suppress(Exception):  # a server already gone
            await client.disconnect()
    clients.clear()


async def run_task_and_watch(cell: Cell, where: dict[str, tuple[str, str, str]],
                             security: SecurityConfig) -> tuple[int, str, list[dict[str, bool]]]:
    """``up --exit-code-from orchestrator`` while the host reads the goals; (exit code, output, readings)."""
    proc = cell.popen("up", "--exit-code-from", "orchestrator")
    done, seen = asyncio.Event(), []
    watcher = asyncio.create_task(watch_goals(where, security, done, seen))
    try:
        out, _ = await asyncio.wait_for(asyncio.to_thread(proc.communicate), 400)
    finally:
        if proc.poll() is None:
            proc.kill()
        done.set()
        await watcher
    return proc.returncode, out, seen


def assert_down_leaves_nothing(cell: Cell) -> None:
    cell.run("down", "-v", "--remove-orphans", timeout=120)
    assert cell.leftovers() == {"containers": [], "volumes": [], "networks": []}


def test_the_image_runs_as_its_own_user_writing_its_outputs(compose_exe: str, tmp_path: Path) -> None:
    """The image's default user and folder: a whole demo in one container writes its tree and journals."""
    cell = Cell(compose_exe, generated(CELL, tmp_path, secure=False))
    try:
        out = cell.run("run", "--rm", "--no-deps", "-T", "orchestrator", "sh", "-c",
                       "id -un && opcua-skills demo --no-live --no-fault && ls demo-output /state/*/journal.jsonl",
                       timeout=300)
        lines = out.stdout.splitlines()
        assert lines[0] == "skills", out.stdout
        assert "SUCCESS" in out.stdout and "demo-tree.xml" in lines, out.stdout
        assert sum(line.endswith("/journal.jsonl") for line in lines) == len(load_cell(CELL)[1]), out.stdout
    finally:
        assert_down_leaves_nothing(cell)


async def test_generated_cell_runs_its_task_and_down_leaves_nothing(compose_exe: str, tmp_path: Path) -> None:
    ports = free_ports(CELL)
    cell = Cell(compose_exe, generated(CELL, tmp_path, secure=False), env={**ports, "OPERATOR_VALUE": OPERATOR_VALUE})
    try:
        rc, out, seen = await run_task_and_watch(cell, goal_reads(CELL, ports), SecurityConfig())
        assert rc == 0 and "SUCCESS" in out, out[-4000:]
        assert seen and all(seen[-1].values()), f"the goals as the host read them last: {seen[-1:]}"
        listing = cell.run("run", "--rm", "--no-deps", "-T", "orchestrator", "ls", "cell-output").stdout.split()
        assert listing, "the orchestrator wrote its final tree into its working folder"
    finally:
        assert_down_leaves_nothing(cell)


async def test_secure_cell_provisions_logs_in_and_reaches_its_goals(compose_exe: str, tmp_path: Path) -> None:
    ports = free_ports(CELL)
    cell = Cell(compose_exe, generated(CELL, tmp_path, secure=True), env={**ports, "OPERATOR_VALUE": OPERATOR_VALUE})
    # the host is a client of its own, as an integrator's UaExpert would be: its certificate trusted, an
    # Observer of its own, and the cell's certificates in its trust folder (the README's commands)
    outbox = tmp_path / "trusted"
    tester = SecurityConfig(secure=True, user="tester", password="tester-password", state_dir=tmp_path / "tester",
                            trust_dir=outbox)
    own = ensure_certificate(tester.own_dir("tester"), "urn:opcua-skills:tester", client=True)
    outbox.mkdir()
    own.cert.chmod(0o644)  # bind-mounted into the container, read as its user
    outbox.chmod(0o777)  # written by the container's user
    try:
        cell.run("run", "--rm", "-T", "-v", f"{own.cert}:/tmp/tester.der:ro", "provision", "sh", "-c",
                 "opcua-skills trust add /tmp/tester.der && opcua-skills user add tester --role Observer --password-stdin",
                 input="tester-password\n")
        cell.run("run", "--rm", "-T", "-v", f"{outbox}:/outbox", "provision", "sh", "-c",
                 "python -m opcua_skills.containers.provision /cell/cell.yaml && cp /shared/pki/trusted/* /outbox/")
        rc, out, seen = await run_task_and_watch(cell, goal_reads(CELL, ports), tester)
        assert rc == 0 and "SUCCESS" in out, out[-4000:]
        assert "without security" not in out
        assert seen and all(seen[-1].values()), f"the goals as the host read them last: {seen[-1:]}"
        users = set()
        for spec in load_cell(CELL)[1]:  # the journals name who commanded each transition
            journal = cell.run("run", "--rm", "--no-deps", "-T", service_name(spec.device), "opcua-skills", "journal",
                               f"/state/{spec.device}/journal.jsonl", "--json").stdout
            users |= {json.loads(line).get("user") for line in journal.splitlines()} - {None}
        assert users == {ORCHESTRATOR}, f"commanded by {users}: the orchestrator logs in as its own user"
    finally:
        assert_down_leaves_nothing(cell)


def test_device_killed_mid_skill_is_restarted_and_its_journal_kept(compose_exe: str, tmp_path: Path) -> None:
    folder = tmp_path / "cell"
    folder.mkdir()
    port = free_port()
    (folder / "station.yaml").write_text((ROOT / "opcua_skills" / "devices" / "station.yaml").read_text())
    (folder / "cell.yaml").write_text(f"cell: Killed\ndevices:\n  - {{file: station.yaml, port: {port}}}\n")
    for p in (tmp_path, folder):
        p.chmod(0o755)
    cell = Cell(compose_exe, generated(folder / "cell.yaml", tmp_path, secure=False), env={"STATION_PORT": str(port)})
    endpoint = f"opc.tcp://127.0.0.1:{port}/"
    try:
        cell.run("up", "-d", "station")
        wait_healthy(cell, "station")
        asyncio.run(start_hang(endpoint))
        first = cell.container("station")
        os.kill(first["State"]["Pid"], signal.SIGKILL)  # a crash: the server process dies, not a `stop`
        deadline = time.monotonic() + 120
        while (again := cell.container("station"))["State"]["Pid"] in (0, first["State"]["Pid"]):
            assert time.monotonic() < deadline, "the restart policy did not bring the device back"
            time.sleep(1)
        assert again["RestartCount"] >= 1
        wait_healthy(cell, "station")
        journal = read_journal(cell)
        assert any(e.get("skill") == "Hang" and e.get("to") == "Execute" for e in journal), journal
        assert journal[-1].get("event") == "restarted" and journal[-1].get("skill") == "Hang", journal[-3:]
        cell.run("down")  # the volume outlives the containers
        cell.run("up", "-d", "station")
        assert read_journal(cell)[:len(journal)] == journal
    finally:
        assert_down_leaves_nothing(cell)


def test_a_shared_service_serves_every_device_of_its_group(compose_exe: str, tmp_path: Path) -> None:
    """``cell compose --shared``: one container, one server, both devices in their own namespaces at
    its published port, healthy only with both (the image is the one built above)."""
    folder = tmp_path / "cell"
    folder.mkdir()
    port = free_port()
    station = (ROOT / "opcua_skills" / "devices" / "station.yaml").read_text()
    for name in ("Press", "Feeder"):
        (folder / f"{name.lower()}.yaml").write_text(station.replace("device: Station", f"device: {name}"))
    (folder / "cell.yaml").write_text(f"cell: Shared\ndevices:\n  - {{file: press.yaml, port: {port}}}\n"
                                      "  - {file: feeder.yaml}\n")
    for p in (tmp_path, folder):
        p.chmod(0o755)
    cell = Cell(compose_exe, generated(folder / "cell.yaml", tmp_path, secure=False, processes=1),
                env={"PRESS_PORT": str(port)})
    try:
        cell.run("up", "-d", "devices")
        wait_healthy(cell, "devices")
        asyncio.run(assert_serves(f"opc.tcp://127.0.0.1:{port}/", ["Press", "Feeder"]))
    finally:
        assert_down_leaves_nothing(cell)


async def assert_serves(endpoint: str, devices: list[str]) -> None:
    async with Client(endpoint, timeout=5) as client:
        for device in devices:
            idx = await client.get_namespace_index(f"urn:opcua-skills:{device}")
            assert await client.get_node(ua.NodeId(f"{device}.Skills.Move.StateCur", idx)).read_value() == 16  # Idle


def wait_healthy(cell: Cell, service: str, timeout: float = 180.0) -> None:
    deadline = time.monotonic() + timeout
    while (health := cell.container(service)["State"].get("Health", {}).get("Status")) != "healthy":
        assert time.monotonic() < deadline, f"{service} is {health} after {timeout} s"
        time.sleep(1)


async def start_hang(endpoint: str) -> None:
    """Start the station's Hang skill (it runs for an hour) and wait until it executes."""
    async with Client(endpoint, timeout=5) as client:
        idx = await client.get_namespace_index("urn:opcua-skills:Station")
        skill = client.get_node(ua.NodeId("Station.Skills.Hang", idx))
        await skill.call_method(ua.NodeId("Station.Skills.Hang.Start", idx))
        for _ in range(50):
            if await client.get_node(ua.NodeId("Station.Skills.Hang.StateCur", idx)).read_value() == EXECUTE:
                return
            await asyncio.sleep(0.1)
        raise AssertionError("Hang never reached Execute")


def read_journal(cell: Cell) -> list[dict[str, object]]:
    out = cell.run("exec", "-T", "station", "opcua-skills", "journal", "/state/Station/journal.jsonl", "--json")
    return [json.loads(line) for line in out.stdout.splitlines()]
