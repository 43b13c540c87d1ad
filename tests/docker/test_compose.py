"""`opcua-skills cell compose`: the compose file made from a cell file (no engine needed).

docker/compose.yaml must be exactly the generation for devices/cell.yaml; any cell a user writes
gets one service per device (its port from the cell file, an OPC UA healthcheck in shell form, its
state on a volume of its own), the orchestrator running the cell's task once every device is
healthy, one build of one image; ``--secure`` adds the provisioning and serves secure only;
``--shared`` / ``--processes N`` put groups of devices on shared servers, a service each.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from opcua_skills.containers.command import compose_text

ROOT = Path(__file__).resolve().parents[2]
DEVICES = ROOT / "opcua_skills" / "devices"


def write_cell(folder: Path, devices: dict[str, int], *, subfolder: str = "") -> Path:
    """A cell of test-double stations named ``devices`` (name -> port), device files in ``subfolder``."""
    station = (DEVICES / "station.yaml").read_text()
    (folder / subfolder).mkdir(parents=True, exist_ok=True)
    entries = []
    for name, port in devices.items():
        file = f"{subfolder}{name.lower()}.yaml"
        (folder / file).write_text(station.replace("device: Station", f"device: {name}"))
        entries.append(f"  - {{file: {file}, port: {port}}}")
    cell = folder / "cell.yaml"
    cell.write_text("cell: UserCell\ndevices:\n" + "\n".join(entries) + "\ntask:\n  goals: []\n")
    return cell


def compose(cell: Path, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "opcua_skills", "cell", "compose", str(cell), *args],
                          capture_output=True, text=True, timeout=60, cwd=cwd, check=False)


def test_committed_compose_file_is_the_generation_for_the_cell() -> None:
    text, _ = compose_text(ROOT / "devices" / "cell.yaml", False, ROOT / "docker")
    assert (ROOT / "docker" / "compose.yaml").read_text() == text, (
        "docker/compose.yaml is stale: run `opcua-skills cell compose devices/cell.yaml -o docker/compose.yaml`")


def test_every_device_of_a_user_cell_gets_its_service(tmp_path: Path) -> None:
    cell = write_cell(tmp_path / "line", {"Press": 5001, "Feeder_2": 5002}, subfolder="parts/")
    (tmp_path / "deploy").mkdir()
    out = compose(cell, "-o", str(tmp_path / "deploy" / "compose.yaml"), cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    doc = yaml.safe_load((tmp_path / "deploy" / "compose.yaml").read_text())
    services = doc["services"]
    assert list(services) == ["press", "feeder-2", "orchestrator"]
    builds = [name for name, s in services.items() if "build" in s]
    assert len(builds) == 1 and all(s["image"] == "opcua-skills:latest" for s in services.values())
    for name, file, port, var in (("press", "parts/press.yaml", 5001, "PRESS_PORT"),
                                  ("feeder-2", "parts/feeder_2.yaml", 5002, "FEEDER_2_PORT")):
        s = services[name]
        assert s["command"] == ["opcua-skills", "serve", f"/cell/{file}", "--host", "0.0.0.0", "--port", str(port),
                                "--state-dir", "/state"]
        assert s["ports"] == [f"${{OPCUA_SKILLS_PUBLISH:-127.0.0.1}}:${{{var}:-{port}}}:{port}"]
        assert s["volumes"] == ["../line:/cell:ro", f"{name}-state:/state"]
        test = s["healthcheck"]["test"]
        assert test[0] == "CMD-SHELL" and "opcua_skills.containers.health" in test[1], test
        assert f"opc.tcp://127.0.0.1:{port}/" in test[1] and "start_period" in s["healthcheck"]
    run = services["orchestrator"]
    assert run["depends_on"] == {"press": {"condition": "service_healthy"}, "feeder-2": {"condition": "service_healthy"}}
    assert "cell run /cell/cell.yaml" in run["command"][2]
    assert "--endpoint opc.tcp://press:5001/ --endpoint opc.tcp://feeder-2:5002/" in run["command"][2]
    assert set(doc["volumes"]) == {"press-state", "feeder-2-state", "orchestrator-state", "orchestrator-output"}


def test_secure_cell_provisions_first_and_serves_secure_only(tmp_path: Path) -> None:
    cell = write_cell(tmp_path, {"Press": 5001})
    out = compose(cell, "--secure", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    services = yaml.safe_load(out.stdout)["services"]
    assert list(services) == ["provision", "press", "orchestrator"]
    assert "build" in services["provision"] and "opcua_skills.containers.provision" in services["provision"]["command"]
    assert "shared:/shared" in services["provision"]["volumes"]
    press = services["press"]
    assert press["depends_on"] == {"provision": {"condition": "service_healthy"}}
    assert press["command"][2].endswith("--state-dir /state --secure") and "shared:/shared:ro" in press["volumes"]
    assert "--secure --user health" in press["healthcheck"]["test"][1]
    assert "--secure --user orchestrator" in services["orchestrator"]["command"][2]


def test_compose_files_are_valid_for_docker_compose(tmp_path: Path) -> None:
    exe = shutil.which("docker-compose")
    assert exe, "docker-compose is missing: .ci/run installs Debian's docker-compose package"
    cell = write_cell(tmp_path, {"Press": 5001, "Feeder": 5002})
    for args in ([], ["--secure"], ["--shared"], ["--processes", "2", "--secure"]):
        assert compose(cell, *args, "-o", str(tmp_path / "compose.yaml"), cwd=tmp_path).returncode == 0
        for file in (tmp_path / "compose.yaml", ROOT / "docker" / "compose.yaml"):
            out = subprocess.run([exe, "-f", str(file), "config", "-q"], capture_output=True, text=True, timeout=60,
                                 check=False)
            assert out.returncode == 0, f"{file}: {out.stderr}"


@pytest.mark.parametrize("name", ["Orchestrator", "Health", "Provision"])
def test_a_device_named_like_a_cell_service_is_refused(tmp_path: Path, name: str) -> None:
    out = compose(write_cell(tmp_path, {name: 5001}), cwd=tmp_path)
    assert out.returncode == 2 and out.stderr.count("\n") == 1 and "reserved" in out.stderr, out.stderr


def test_a_bad_cell_file_is_one_line_naming_it(tmp_path: Path) -> None:
    cell = tmp_path / "cell.yaml"
    cell.write_text("cell: C\ndevices:\n  - {file: missing.yaml, port: 1}\n")
    out = compose(cell, cwd=tmp_path)
    assert out.returncode == 2 and out.stderr.startswith("error: ") and out.stderr.count("\n") == 1, out.stderr
    assert "missing.yaml" in out.stderr and "Traceback" not in out.stderr


def test_shared_and_processes_place_devices_on_shared_servers_clients_see_the_same_devices(tmp_path: Path) -> None:
    """``--shared`` / ``--processes N`` as `cell up` has them: a service per group of devices, one
    server each on the group's first port; the orchestrator gets each server once; every group's
    healthcheck names each of its devices."""
    cell = write_cell(tmp_path, {"Press": 5001, "Feeder": 5002, "Oven": 5003})
    out = compose(cell, "--shared", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    services = yaml.safe_load(out.stdout)["services"]
    assert list(services) == ["devices", "orchestrator"]
    shared = services["devices"]
    assert shared["command"] == ["opcua-skills", "serve", "/cell/press.yaml", "/cell/feeder.yaml", "/cell/oven.yaml",
                                 "--shared", "--server-name", "UserCell", "--host", "0.0.0.0", "--port", "5001",
                                 "--state-dir", "/state"]
    assert shared["ports"] == ["${OPCUA_SKILLS_PUBLISH:-127.0.0.1}:${PRESS_PORT:-5001}:5001"]
    assert "health opc.tcp://127.0.0.1:5001/ --device Press --device Feeder --device Oven" in \
        shared["healthcheck"]["test"][1]
    run = services["orchestrator"]["command"][2]
    assert run.count("--endpoint") == 1 and "--endpoint opc.tcp://devices:5001/" in run
    assert services["orchestrator"]["depends_on"] == {"devices": {"condition": "service_healthy"}}

    doc = yaml.safe_load(compose(cell, "--processes", "2", cwd=tmp_path).stdout)
    services = doc["services"]
    assert list(services) == ["devices-1", "devices-2", "orchestrator"]
    assert services["devices-1"]["command"][2:4] == ["/cell/press.yaml", "/cell/feeder.yaml"]
    assert services["devices-2"]["command"][2:6] == ["/cell/oven.yaml", "--shared", "--server-name", "UserCell-2"]
    assert "--device Oven" in services["devices-2"]["healthcheck"]["test"][1]
    assert "--endpoint opc.tcp://devices-1:5001/ --endpoint opc.tcp://devices-2:5003/" in \
        services["orchestrator"]["command"][2]
    assert set(doc["volumes"]) == {"devices-1-state", "devices-2-state", "orchestrator-state", "orchestrator-output"}

    secure = yaml.safe_load(compose(cell, "--processes", "2", "--secure", cwd=tmp_path).stdout)["services"]
    assert secure["provision"]["command"][4:8] == ["--server", "UserCell-1", "--server", "UserCell-2"]
    assert "/state/UserCell-1/pki" in secure["devices-1"]["command"][2]  # the shared server's own certificate

    bad = compose(cell, "--processes", "4", cwd=tmp_path)
    assert bad.returncode == 2 and "--processes 4: between 1 and the cell's 3 devices" in bad.stderr, bad.stderr
