"""docker/compose.yaml is valid (docker-compose config) and matches devices/cell.yaml."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import yaml

from opcua_skills.model import load_cell

ROOT = Path(__file__).resolve().parents[2]


def test_compose_file_is_valid_and_matches_the_cell() -> None:
    exe = shutil.which("docker-compose")
    assert exe, "docker-compose is missing: .ci/run installs Debian's docker-compose package"
    out = subprocess.run([exe, "-f", str(ROOT / "docker" / "compose.yaml"), "config"], capture_output=True,
                         text=True, timeout=60, check=False)
    assert out.returncode == 0, out.stderr
    config = yaml.safe_load(out.stdout)
    services = config["services"]
    cell, devices = load_cell(ROOT / "opcua_skills" / "devices" / "cell.yaml")
    assert set(services) == {d.device.lower() for d in devices} | {"orchestrator"}
    for entry, spec in zip(cell.devices, devices, strict=True):
        service = services[spec.device.lower()]
        assert service["command"][:2] == ["opcua-skills", "serve"]
        assert service["command"][2].endswith(f"/devices/{entry.file}")
        assert "healthcheck" in service
        assert f"opc.tcp://{spec.device.lower()}:4840/" in services["orchestrator"]["environment"]["OPCUA_SKILLS_ENDPOINTS"]
    assert set(services["orchestrator"]["depends_on"]) == {d.device.lower() for d in devices}
    dockerfile = (ROOT / "docker" / "Dockerfile").read_text()
    assert "USER skills" in dockerfile and "python:3.11-slim" in dockerfile
