"""Every command of the README's tour, given bad input: one line of error, never a traceback.

A port in use names the port and starts nothing (``demo --web`` starts no device server);
malformed or unreachable endpoints are caught before any wait; missing arguments print the
usage with exit 2; empty results say what there is instead.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

pytestmark = pytest.mark.timeout(300)

ROOT = Path(__file__).resolve().parents[2]
DEVICES = ROOT / "devices"

README_DEVICE = """device: Axis
driver: linear_axis
state:     {Position: {type: Double, unit: m}, PoweredOn: {type: Boolean}, Error: {type: Boolean}}
conditions:
  TargetSet: {predicate: axis.target_set, expr: "Target >= 0"}
  AtTarget:  {predicate: axis.at_target, expr: "abs(Position - Target) <= 0.001"}
skills:
  MoveAbsolute:
    parameters: {Target: {type: Double, unit: m, min: 0.0, max: 1.0, default: -1.0, unset: -1.0}}
    pre: [TargetSet]
    post: [AtTarget]
"""


@pytest.fixture(scope="module")
def busy_port() -> Iterator[int]:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        yield s.getsockname()[1]


@pytest.fixture(scope="module")
def closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory, busy_port: int) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("bad")
    (d / "readme-axis.yaml").write_text(README_DEVICE)
    (d / "misspelled.yaml").write_text((DEVICES / "station.yaml").read_text().replace("driver: testdouble",
                                                                                       "driver: testdoubles"))
    (d / "busy-cell.yaml").write_text(f"cell: Busy\ndevices:\n  - {{file: {DEVICES / 'station.yaml'}, "
                                      f"port: {busy_port}}}\ntask: {{goals: [station.at_target]}}\n")
    (d / "journal.jsonl").write_text('{"seq": 1, "device": "Station", "skill": "Move", "from": "Idle", '
                                     '"to": "Starting"}\n')
    (d / "tree.xml").write_text("<root BTCPP_format='4'><BehaviorTree ID='M'><Nope/></BehaviorTree></root>")
    return {p.stem: p for p in d.iterdir()}


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OPCUA_SKILLS_STATE_DIR": str(cwd / "state")}
    env.pop("OPCUA_SKILLS_ENDPOINTS", None)
    return subprocess.run([sys.executable, "-m", "opcua_skills", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=60, stdin=subprocess.DEVNULL)


def cases(f: dict[str, Path], busy: int, closed: int) -> list[tuple[list[str], int, str]]:
    """(arguments, exit code, text the error must contain)."""
    unreachable = f"opc.tcp://127.0.0.1:{closed}/"
    cell = str(DEVICES / "cell.yaml")
    return [
        (["serve", str(f["readme-axis"]), "--port", "0"], 2, "needs the state variable Velocity"),
        (["serve", str(f["misspelled"]), "--port", "0"], 2, "unknown driver 'testdoubles'"),
        (["serve", "nope.yaml"], 2, "nope.yaml: cannot read"),
        (["serve", str(DEVICES / "station.yaml"), "--port", str(busy)], 1, f"port {busy} on 127.0.0.1 is in use"),
        (["serve"], 2, "usage:"),
        (["journal", "nope.jsonl"], 2, "nope.jsonl"),
        (["journal", str(f["journal"]), "--skill", "Nope"], 1, "no skill Nope in this journal; skills: Move"),
        (["demo", "--web", "--port", str(busy)], 1, f"port {busy} on 127.0.0.1 is in use"),
        (["demo", "--cell", "nope.yaml"], 2, "nope.yaml: cannot read"),
        (["cell", "up", str(f["busy-cell"])], 1, f"port {busy} on 127.0.0.1 is in use"),
        (["cell", "up", "nope.yaml"], 2, "cannot read"),
        (["cell"], 2, "usage:"),
        (["cell", "run", cell, "--endpoint", unreachable, "--no-live"], 1, f"cannot connect to {unreachable}"),
        (["cell", "run", cell, "--endpoint", "127.0.0.1:4841"], 2, "expected opc.tcp://host:port/"),
        (["browse", "127.0.0.1:5012"], 2, "endpoint '127.0.0.1:5012': expected opc.tcp://host:port/"),
        (["browse"], 2, "no endpoints"),
        (["browse", unreachable], 1, f"cannot connect to {unreachable}"),
        (["browse", "--endpoints-file", "nope.endpoints"], 2, "nope.endpoints: cannot read"),
        (["run", str(f["tree"])], 2, "no endpoints"),
        (["run"], 2, "give a tree file or --goal"),
        (["run", str(f["tree"]), "--endpoint", unreachable], 1, f"cannot connect to {unreachable}"),
        (["run", "--goal", "axis.at_target"], 2, "no endpoints"),
        (["plan", "--goal", "axis.flying"], 2, "no endpoints"),
        (["plan"], 2, "usage:"),
        (["plan", "--goal", "x", "--endpoint", "http://127.0.0.1:1/"], 2, "expected opc.tcp://host:port/"),
        (["plan", "--goal", "x", "--endpoint", unreachable, "--dataflow", "a=b"], 2, "--dataflow 'a=b'"),
        (["discovery", "--port", str(busy)], 1, f"port {busy} on 127.0.0.1 is in use"),
        (["dashboard"], 2, "no endpoints"),
        (["dashboard", "--endpoint", unreachable, "--port", str(busy)], 1, f"port {busy} on 127.0.0.1 is in use"),
        (["check", str(f["readme-axis"]), str(DEVICES / "station.yaml")], 2, "needs the state variable Velocity"),
        (["check", "nope.yaml"], 2, "nope.yaml: cannot read"),
        (["check"], 2, "usage:"),
        (["user", "add"], 2, "usage:"),
        (["trust", "add", "nope.der"], 2, "nope.der"),
        (["nosuchcommand"], 2, "invalid choice"),
    ]


def test_every_tour_command_with_bad_input_answers_one_error_line(files: dict[str, Path], busy_port: int,
                                                                   closed_port: int, tmp_path: Path) -> None:
    failures = []
    for args, code, text in cases(files, busy_port, closed_port):
        t0 = time.monotonic()
        done = cli(*args, cwd=tmp_path)
        took = time.monotonic() - t0
        output = done.stdout + done.stderr
        problem = ("a traceback" if "Traceback" in output else f"exit {done.returncode}, not {code}"
                   if done.returncode != code else f"no {text!r}" if text not in done.stderr
                   else "it started servers" if "serving at" in output else f"{took:.1f} s" if took > 15 else "")
        if problem:
            failures.append(f"opcua-skills {' '.join(args)}: {problem}\n{output[-600:]}")
    assert not failures, "\n\n".join(failures)


def test_check_reports_each_file_of_a_directory_and_the_cell(tmp_path: Path) -> None:
    done = cli("check", str(DEVICES), cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    for name in ("axis", "robot", "hmi", "safety", "station"):
        assert f"{name}.yaml:" in done.stdout
    assert "cell.yaml: cell PaperModule: Safety, Axis, Robot, HMI" in done.stdout


def test_serve_and_discovery_have_different_default_ports(tmp_path: Path) -> None:
    serve = cli("serve", "--help", cwd=tmp_path).stdout
    discovery = cli("discovery", "--help", cwd=tmp_path).stdout
    assert "default 4850" in serve and "default 4840" in discovery


def test_top_level_help_says_what_the_tool_is_for_and_links_the_docs(tmp_path: Path) -> None:
    out = cli("--help", cwd=tmp_path).stdout
    assert "OPC UA skill servers" in out
    assert "docs/architecture.md" in out and "docs/wire-contract.md" in out
    assert "DESIGN" not in out
