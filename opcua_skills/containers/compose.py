"""A cell file made into a compose file: one container per device (or per group of devices sharing a
server), the orchestrator running the task.

``compose_document`` is pure (a cell and its device files in, a compose document out); ``CellLayout``
says where the cell's files and the image's build context are, relative to the compose file.

Inside every container (docker/Dockerfile): ``/cell`` is the folder of the cell's files, mounted
read-only (editing a device file needs a restart, not a rebuild); ``/state`` is the service's own
named volume and its state root (a device's journal is ``/state/<Device>/journal.jsonl``); ``/data``
is the working folder (the orchestrator's output). In secure mode the ``provision`` service first
makes every application's certificate, the shared trust list and the users on the ``shared`` volume
(``opcua_skills.containers.provision``); each service links its state root to them (read-only) and
serves or connects secure only, the orchestrator as its own Engineer.

``processes=N`` (``cell compose --shared`` is N = 1) places the devices as ``cell up --shared`` /
``--processes N`` does: consecutive groups (``process.device_groups``), each one service
(``devices``, or ``devices-1`` ... ``devices-N``) running ``serve --shared`` of its devices on one
server, on the group's first device's port, with the application name ``<Cell>`` or ``<Cell>-<k>``.
Clients see the same devices (own namespaces, objects, journals under ``/state/<Device>``) at
the shared endpoint ``opc.tcp://<service>:<port>/``; its healthcheck checks every device of its
group (``health --device``).
"""

from __future__ import annotations

import os
import re
import shlex
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from ..model import CellSpec, DeviceSpec
from ..process import device_groups

__all__ = ["CellLayout", "compose_document", "render", "layout_for", "service_name", "port_variable", "IMAGE",
           "ORCHESTRATOR", "HEALTH_USER"]

IMAGE = "opcua-skills:latest"
ORCHESTRATOR = "orchestrator"
"""The orchestrator's service, application (certificate) and user name."""
PROVISION = "provision"
HEALTH_USER = "health"
"""The Observer the secure healthchecks log in as."""
CONTAINER_PORT = 4840
"""A device's port inside its container when the cell file leaves the port to the OS (0)."""
CELL_DIR, STATE_DIR, SHARED_DIR = "/cell", "/state", "/shared"
RESERVED = {ORCHESTRATOR, PROVISION, HEALTH_USER}
READY_FILE = "/tmp/provisioned"
"""Written by the provisioning service (in its own container) when the shared volume is ready."""
CHECK_TIMING = {"interval": "5s", "timeout": "20s", "retries": 5, "start_period": "60s"}


@dataclass(frozen=True)
class CellLayout:
    """Paths as the compose file names them (relative to its folder) and as the containers see them."""

    cell_source: str
    """The host folder mounted at /cell, relative to the compose file's folder."""
    cell_file: str
    """The cell file inside /cell (POSIX path)."""
    device_files: tuple[str, ...]
    """Each device file inside /cell, in the cell's order."""
    build_context: str | None
    """The project folder holding docker/Dockerfile, relative to the compose file's folder; None: no build."""


def layout_for(cell_file: Path, device_files: list[Path], out_dir: Path, project: Path | None) -> CellLayout:
    """The layout of a cell whose files are on this machine, for a compose file written into ``out_dir``.

    /cell is the deepest folder holding the cell file and every device file (they may sit beside or
    below the cell file, or elsewhere); paths stay as given (symlinks are not resolved), so the
    committed compose file does not depend on where the checkout is.
    """
    files = [Path(os.path.abspath(p)) for p in (cell_file, *device_files)]
    root = Path(os.path.commonpath([str(f.parent) for f in files]))
    out = os.path.abspath(out_dir)

    def inside(p: Path) -> str:
        return p.relative_to(root).as_posix()

    return CellLayout(cell_source=_relative(root, out), cell_file=inside(files[0]),
                      device_files=tuple(inside(f) for f in files[1:]),
                      build_context=_relative(Path(os.path.abspath(project)), out) if project is not None else None)


def _relative(path: Path, start: str) -> str:
    rel = Path(os.path.relpath(path, start)).as_posix()
    return rel if rel.startswith("..") or rel == "." else f"./{rel}"


def service_name(device: str) -> str:
    """The compose service (and host name) of a device: lower case, ``_`` made ``-`` (DNS labels)."""
    return device.lower().replace("_", "-")


def port_variable(device: str) -> str:
    """The environment variable that moves a device's published host port, e.g. ``AXIS_PORT``."""
    return re.sub(r"[^A-Z0-9]", "_", device.upper()) + "_PORT"


def _server_groups(cell: CellSpec, devices: list[DeviceSpec], processes: int | None) -> list[tuple[str, str, list[int]]]:
    """(service, application name, device indices) of each server: one per device, or shared groups."""
    if processes is None:
        names = [service_name(d.device) for d in devices]
        for name in names:
            if name in RESERVED or names.count(name) > 1:
                raise ValueError(f"device service name {name!r} is {'reserved' if name in RESERVED else 'repeated'}: "
                                 f"rename the device (services {', '.join(sorted(RESERVED))} are the cell's own)")
        return [(name, d.device, [i]) for i, (name, d) in enumerate(zip(names, devices, strict=True))]
    if not 1 <= processes <= max(1, len(devices)):
        raise ValueError(f"--processes {processes}: between 1 and the cell's {len(devices)} devices")
    groups = device_groups(len(devices), processes)
    if len(groups) == 1:
        return [("devices", cell.cell, groups[0])]
    return [(f"devices-{k}", f"{cell.cell}-{k}", g) for k, g in enumerate(groups, start=1)]


def compose_document(cell: CellSpec, devices: list[DeviceSpec], layout: CellLayout, *,
                     secure: bool = False, image: str = IMAGE, processes: int | None = None) -> dict[str, Any]:
    """The compose document of ``cell``, a service per device (``processes`` None) or per group of
    devices on one shared server; ValueError if a device's service name is taken or repeated."""
    secure = secure or cell.secure or any(d.secure for d in devices)
    servers = _server_groups(cell, devices, processes)
    names = [name for name, _app, _group in servers]
    cell_mount = f"{layout.cell_source}:{CELL_DIR}:ro"
    shared_mount = [f"shared:{SHARED_DIR}:ro"] if secure else []
    services: dict[str, Any] = {}
    volumes: dict[str, Any] = {}
    first = PROVISION if secure else names[0] if names else ORCHESTRATOR

    def service(name: str, **spec: Any) -> dict[str, Any]:
        out: dict[str, Any] = {"image": image}
        if name == first and layout.build_context is not None:
            out["build"] = {"context": layout.build_context, "dockerfile": "docker/Dockerfile"}
        out.update(spec)
        services[name] = out
        return out

    if secure:
        extra = [arg for _name, app, _g in servers if processes is not None for arg in ("--server", app)]
        service(PROVISION, command=["python", "-m", "opcua_skills.containers.provision", f"{CELL_DIR}/{layout.cell_file}",
                                    *extra, "--ready-file", READY_FILE],
                environment={"OPCUA_SKILLS_STATE_DIR": SHARED_DIR},  # also for `run provision opcua-skills user ...`
                volumes=[cell_mount, f"shared:{SHARED_DIR}"],
                healthcheck={"test": ["CMD-SHELL", f"test -e {READY_FILE}"], **CHECK_TIMING})
        volumes["shared"] = {}
    endpoint_of: dict[int, str] = {}
    for name, app, group in servers:
        lead, entry = devices[group[0]], cell.devices[group[0]]  # the group's server takes its first device's port
        port = entry.port or CONTAINER_PORT
        published = f"${{{port_variable(lead.device)}:-{entry.port}}}" if entry.port else ""
        serve = ["opcua-skills", "serve", *(f"{CELL_DIR}/{layout.device_files[i]}" for i in group)]
        if processes is not None:
            serve += ["--shared", "--server-name", app]
        serve += ["--host", "0.0.0.0", "--port", str(port), "--state-dir", STATE_DIR]
        check = ["python", "-m", "opcua_skills.containers.health", f"opc.tcp://127.0.0.1:{port}/"]
        if processes is not None:
            check += [arg for i in group for arg in ("--device", devices[i].device)]
        health = shlex.join(check)
        if secure:
            serve.append("--secure")
            health = f"{_password(HEALTH_USER)} {health} --secure --user {HEALTH_USER}"
        spec_out = service(
            name,
            command=_secure_command([app, HEALTH_USER], serve) if secure else serve,
            ports=[f"${{OPCUA_SKILLS_PUBLISH:-127.0.0.1}}:{published}:{port}"],
            volumes=[cell_mount, f"{name}-state:{STATE_DIR}", *shared_mount],
            restart="unless-stopped",
            healthcheck={"test": ["CMD-SHELL", health], **CHECK_TIMING})
        if secure:
            spec_out["depends_on"] = {PROVISION: {"condition": "service_healthy"}}
        volumes[f"{name}-state"] = {}
        for i in group:
            endpoint_of[i] = f"opc.tcp://{name}:{port}/"
    endpoints = list(dict.fromkeys(endpoint_of[i] for i in range(len(devices))))
    run = ["opcua-skills", "cell", "run", f"{CELL_DIR}/{layout.cell_file}", "--no-live"]  # output: /data/cell-output
    for url in endpoints:
        run += ["--endpoint", url]
    if secure:
        run += ["--secure", "--user", ORCHESTRATOR]
    # OPERATOR_VALUE answers an operator's request (cell run --operator-value); TASK_TIMEOUT bounds the task
    options = ' $${OPERATOR_VALUE:+--operator-value "$$OPERATOR_VALUE"} $${TASK_TIMEOUT:+--timeout "$$TASK_TIMEOUT"}'
    login = f"{_links([ORCHESTRATOR])} && export {_password(ORCHESTRATOR)} && " if secure else ""
    orchestrator: dict[str, Any] = {
        "command": ["sh", "-c", f"{login}exec {shlex.join(run)}{options}"],
        "environment": {"OPERATOR_VALUE": "${OPERATOR_VALUE:-}", "TASK_TIMEOUT": "${TASK_TIMEOUT:-}"},
        "volumes": [cell_mount, f"{ORCHESTRATOR}-state:{STATE_DIR}", f"{ORCHESTRATOR}-output:/data", *shared_mount],
        "depends_on": {name: {"condition": "service_healthy"} for name in names}}
    if secure and not names:
        orchestrator["depends_on"] = {PROVISION: {"condition": "service_healthy"}}
    service(ORCHESTRATOR, **orchestrator)
    volumes[f"{ORCHESTRATOR}-state"] = {}
    volumes[f"{ORCHESTRATOR}-output"] = {}
    return {"services": services, "volumes": volumes}


def _links(apps: list[str]) -> str:
    """Shell commands that point a service's state root at the shared secure state (users, trust, certificates)."""
    own = " ".join(f"{STATE_DIR}/{a}" for a in apps)
    links = [f"ln -sfn {SHARED_DIR}/users.json {STATE_DIR}/users.json", f"ln -sfn {SHARED_DIR}/pki {STATE_DIR}/pki"]
    links += [f"ln -sfn {SHARED_DIR}/{a}/pki {STATE_DIR}/{a}/pki" for a in apps]
    return " && ".join([f"mkdir -p {own}", *links])


def _secure_command(apps: list[str], argv: list[str]) -> list[str]:
    return ["sh", "-c", f"{_links(apps)} && exec {shlex.join(argv)}"]


def _password(user: str) -> str:
    """The shell assignment of ``user``'s password (made by provisioning) to $OPCUA_SKILLS_PASSWORD."""
    return f'OPCUA_SKILLS_PASSWORD="$$(cat {SHARED_DIR}/{user}.password)"'


class _Dumper(yaml.SafeDumper):
    """Lists of scalars on one line (commands, ports, volumes), everything else in block style."""

    def represent_scalar_list(self, data: list[Any]) -> yaml.SequenceNode:
        flow = all(isinstance(item, str | int) for item in data)
        return self.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_Dumper.add_representer(list, _Dumper.represent_scalar_list)


def render(document: dict[str, Any], header: str) -> str:
    """The compose file's text: ``header`` as comment lines, then the document (key order kept)."""
    comment = "".join(f"# {line}".rstrip() + "\n" for line in header.splitlines())
    return comment + yaml.dump(document, Dumper=_Dumper, sort_keys=False, width=10_000, default_flow_style=False)
