"""A real container engine for the tests: docker-compose against the Docker API at $DOCKER_HOST.

``engine_or_skip()`` finds it or skips with a loud reason; under CI (``CI=true``, where ``.ci/run``
starts an engine) a missing engine is a failure instead. ``Cell`` drives one compose project with a
name of its own, so runs never meet other projects' containers, and ``leftovers`` lists what a
project still holds (containers, volumes, networks) through the Docker API.
"""

from __future__ import annotations

import http.client
import json
import os
import shutil
import socket
import subprocess
import urllib.parse
import uuid
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]


class _UnixConnection(http.client.HTTPConnection):
    def __init__(self, path: str, timeout: float) -> None:
        super().__init__("localhost", timeout=timeout)
        self.socket_path = path

    def connect(self) -> None:
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.sock.settimeout(self.timeout)
        self.sock.connect(self.socket_path)


def api(path: str, timeout: float = 10.0) -> Any:
    """GET a Docker API path; the parsed JSON (or text) answer, OSError when the engine is unreachable."""
    host = os.environ.get("DOCKER_HOST", "unix:///var/run/docker.sock")
    if not host.startswith("unix://"):
        raise OSError(f"DOCKER_HOST={host}: only unix sockets are supported by these tests")
    conn = _UnixConnection(host[len("unix://"):], timeout)
    try:
        conn.request("GET", path)
        response = conn.getresponse()
        body = response.read().decode()
    finally:
        conn.close()
    if response.status != 200:
        raise OSError(f"GET {path}: HTTP {response.status}: {body[:200]}")
    return json.loads(body) if body.lstrip().startswith(("{", "[")) else body


def engine_or_skip() -> str:
    """The docker-compose executable, when an engine answers; else skip loudly (fail under CI)."""
    reason = None
    exe = shutil.which("docker-compose")
    if exe is None:
        reason = "docker-compose is not installed"
    else:
        try:
            api("/_ping", timeout=5.0)
        except OSError as exc:
            reason = f"no container engine answers at {os.environ.get('DOCKER_HOST', 'unix:///var/run/docker.sock')}: {exc}"
    if reason is None:
        assert exe is not None
        return exe
    message = (f"CONTAINER TESTS NOT RUN: {reason} (.ci/run starts one; see README, Containers)")
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(message)
    warnings.warn(message, stacklevel=2)
    pytest.skip(message)


@dataclass
class Cell:
    """One compose project from ``file``; ``env`` is the environment of every docker-compose call."""

    exe: str
    file: Path
    env: dict[str, str] = field(default_factory=dict)
    project: str = field(default_factory=lambda: f"ocstest{uuid.uuid4().hex[:10]}")

    def command(self, *args: str) -> list[str]:
        return [self.exe, "-f", str(self.file), "-p", self.project, *args]

    def run(self, *args: str, timeout: float = 300.0, input: str | None = None,
            check: bool = True) -> subprocess.CompletedProcess[str]:
        out = subprocess.run(self.command(*args), capture_output=True, text=True, timeout=timeout, input=input,
                             env={**os.environ, **self.env}, check=False)
        if check and out.returncode != 0:
            raise AssertionError(f"docker-compose {' '.join(args)} exited {out.returncode}:\n{out.stdout[-3000:]}\n"
                                 f"{out.stderr[-3000:]}")
        return out

    def popen(self, *args: str) -> subprocess.Popen[str]:
        return subprocess.Popen(self.command(*args), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                env={**os.environ, **self.env})

    def container(self, service: str) -> dict[str, Any]:
        """The Docker API's inspection of the service's (first) container."""
        found = self.containers(service)
        assert found, f"no container for service {service} in project {self.project}"
        return api(f"/containers/{found[0]['Id']}/json")  # type: ignore[no-any-return]

    def containers(self, service: str | None = None) -> list[dict[str, Any]]:
        labels = [f"com.docker.compose.project={self.project}"]
        if service is not None:
            labels.append(f"com.docker.compose.service={service}")
        return api("/containers/json?all=true&filters=" + _filters(labels))  # type: ignore[no-any-return]

    def leftovers(self) -> dict[str, list[str]]:
        """What the project still holds: containers, volumes and networks by name."""
        labels = [f"com.docker.compose.project={self.project}"]
        volumes = api("/volumes?filters=" + _filters(labels)).get("Volumes") or []
        networks = api("/networks?filters=" + _filters(labels))
        return {"containers": [c["Names"][0] for c in self.containers()],
                "volumes": [v["Name"] for v in volumes], "networks": [n["Name"] for n in networks]}


def _filters(labels: list[str]) -> str:
    return urllib.parse.quote(json.dumps({"label": labels}))
