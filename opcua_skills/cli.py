"""opcua-skills: serve simulated production devices as OPC UA skill servers, and compose their
skills into behavior trees that run them.

Each device file (YAML) becomes an OPC UA server publishing its skills; a cell file groups
devices and names a task (goals to plan for, or a tree). Start with `opcua-skills demo`, serve
a cell with `cell up` and run its task with `cell run`, or `browse`, `plan` and `run` against
any servers. Docs: docs/architecture.md (how it fits together), docs/wire-contract.md (what a
client may rely on on the wire), README.md (a tour of the commands).
"""

# Each sub-command is one function ``cmd_<name>``.

from __future__ import annotations

import argparse
import asyncio
import json
import logging
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .checks import checked_cell, checked_device, is_cell_file
from .model import CellSpec, DeviceSpec, SpecError
from .process import PortInUse, device_groups, ensure_ports_free, run_until_signalled
from .security import commands as security_commands
from .security.commands import add_client_args, add_server_args, client_security, server_security

if TYPE_CHECKING:
    from .web.serve import WebOptions

log = logging.getLogger("opcua_skills")


def _quiet_asyncua() -> None:
    for name in ("asyncua", "asyncua.server", "asyncua.client", "asyncua.common"):
        logging.getLogger(name).setLevel(logging.ERROR)
    # a lost server makes asyncua's publish loop log a traceback; the connection reports the loss
    logging.getLogger("asyncua.client.ua_session.UaSession").setLevel(logging.CRITICAL)


DEFAULT_SERVE_PORT = 4850  # discovery keeps OPC UA's 4840
DEFAULT_DISCOVERY_PORT = 4840


class UsageError(Exception):
    """A command given input it cannot use: one line on stderr, exit 2."""


def load_specs(paths: list[str]) -> list[DeviceSpec]:
    """Load every device file, or exit with the first file's error (file:line: reason)."""
    specs = []
    for p in paths:
        try:
            specs.append(checked_device(p))
        except SpecError as exc:
            print(f"error: {exc}", file=sys.stderr)
            raise SystemExit(2) from None
    return specs


def gather_endpoints(args: argparse.Namespace, cell: CellSpec | None = None) -> list[str]:
    """The endpoints a client command is to use: ``--endpoint``, ``--endpoints-file``, else for a
    cell its endpoints file from ``cell up`` (``<Cell>.endpoints`` here), ``$OPCUA_SKILLS_ENDPOINTS``
    or the cell file's hosts and ports; each checked (UsageError) before anything waits."""
    from .client.endpoints import check_endpoint, read_endpoints_file

    endpoints = list(getattr(args, "endpoint", None) or [])
    file = getattr(args, "endpoints_file", None)
    if file is None and not endpoints and cell is not None and Path(f"{cell.cell}.endpoints").exists():
        file = f"{cell.cell}.endpoints"
    try:
        if file is not None:
            endpoints += read_endpoints_file(file)
        if not endpoints and cell is not None:
            endpoints = os.environ.get("OPCUA_SKILLS_ENDPOINTS", "").replace(",", " ").split()
            if not endpoints:
                endpoints = [f"opc.tcp://{d.host}:{d.port}/" for d in cell.devices if d.port]
        return [check_endpoint(e) for e in endpoints]
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def need_endpoints(args: argparse.Namespace) -> list[str]:
    endpoints = gather_endpoints(args)
    if not endpoints and not getattr(args, "discovery", None):
        raise UsageError("no endpoints: give --endpoint opc.tcp://host:port/ (repeatable), --endpoints-file "
                         "FILE (written by `cell up`) or --discovery URL")
    return endpoints


def describe_device(device: Any) -> str:
    lines = [f"{device.name} at {device.endpoint}"]
    for sname, skill in device.skills.items():
        params = ", ".join(
            f"{p}: {s.type}{'[' + str(s.length) + ']' if s.length else ''}{' ' + s.unit if s.unit else ''}"
            for p, s in skill.spec.parameters.items())
        lines.append(f"  skill {sname}({params})  state {skill.state.label}")
    return "\n".join(lines)


def cmd_serve(args: argparse.Namespace) -> int:
    from .server import DeviceServer, ServerHost

    specs = load_specs(args.devices)
    ports = [args.port] if args.shared else [0 if args.port == 0 else args.port + i for i in range(len(specs))]
    ensure_ports_free([(args.host, p) for p in ports])

    async def main(stop: asyncio.Event) -> int:
        shared = ServerHost(args.server_name, args.host, args.port, server_security(args)) if args.shared else None
        devices = []
        for i, spec in enumerate(specs):
            port = 0 if args.port == 0 else args.port + i
            devices.append(DeviceServer(spec, host=args.host, port=port, shared=shared,
                                        security=server_security(args, spec.secure)))
        try:
            for d in devices:
                await d.start()
            if shared is not None:
                await shared.start()
            for d in devices:
                print(describe_device(d), flush=True)
            if args.register:
                from .client.discovery import register_forever

                servers = [shared] if shared is not None else devices  # a shared server registers once
                registrations = [asyncio.create_task(register_forever(d, args.register)) for d in servers]
            else:
                registrations = []
            print("serving; Ctrl-C stops", flush=True)
            await stop.wait()
            for t in registrations:
                t.cancel()
        finally:
            for d in reversed(devices):
                await d.stop()
            if shared is not None:
                await shared.stop()
        print("stopped", flush=True)
        return 0

    return asyncio.run(run_until_signalled(main))


def cmd_cell_up(args: argparse.Namespace) -> int:
    """Serve every device of a cell without running a task - each on its own server, or
    ``--shared`` on one server, or over ``--processes N`` processes of one shared server each -
    and write the endpoints file that ``cell run``, ``plan``, ``run``, ``browse`` and
    ``dashboard`` read (a device on a shared server has that server's endpoint)."""
    from .client.endpoints import endpoints_file_owner, write_endpoints_file
    from .server import DeviceServer, ServerHost

    cell, specs = checked_cell(args.cell)
    endpoints_file = Path(args.endpoints_file or f"{cell.cell}.endpoints")
    owner = endpoints_file_owner(endpoints_file)
    if owner is not None:
        raise UsageError(f"{endpoints_file} belongs to a running `cell up` (pid {owner}): stop it, or give "
                         "--endpoints-file")
    if args.processes < 1 or args.processes > len(specs):
        raise UsageError(f"--processes {args.processes}: between 1 and the cell's {len(specs)} devices")
    shared = args.shared or args.processes > 1
    groups = device_groups(len(specs), args.processes) if shared else []
    hosts = [args.host or entry.host for entry in cell.devices]
    ports = [0 if args.free_ports else entry.port for entry in cell.devices]
    ensure_ports_free((hosts[g[0]], ports[g[0]]) for g in groups) if shared else ensure_ports_free(
        zip(hosts, ports, strict=True))
    base = Path(args.cell).resolve().parent

    async def main(stop: asyncio.Event) -> int:
        own = groups[0] if shared else list(range(len(specs)))
        host = (ServerHost(cell.cell, hosts[own[0]], ports[own[0]], server_security(args, cell.secure))
                if shared else None)
        devices = [DeviceServer(specs[i], host=hosts[i], port=ports[i], shared=host,
                                security=server_security(args, cell.secure or specs[i].secure)) for i in own]
        others = []
        try:
            for k, g in enumerate(groups[1:], start=2):
                others.append(await _serve_shared([str(base / cell.devices[i].file) for i in g], hosts[g[0]],
                                                  ports[g[0]], f"{cell.cell}-{k}", args))
            for d in devices:
                await d.start()
            if host is not None:
                await host.start()
            for d in devices:
                print(describe_device(d), flush=True)
            endpoints = {d.name: d.endpoint for d in devices}
            for _proc, served in others:
                endpoints.update(served)
            write_endpoints_file(endpoints_file, cell.cell, list(dict.fromkeys(endpoints[s.device] for s in specs)))
            print(f"cell {cell.cell} up; endpoints in {endpoints_file} (for cell run, plan, run, browse and "
                  f"dashboard: --endpoints-file {endpoints_file}); Ctrl-C stops", flush=True)
            await stop.wait()
        finally:
            for d in reversed(devices):
                await d.stop()
            if host is not None:
                await host.stop()
            for proc, _served in others:
                await _stop_process(proc)
            if endpoints_file_owner(endpoints_file) == os.getpid():
                endpoints_file.unlink()
        print("stopped", flush=True)
        return 0

    return asyncio.run(run_until_signalled(main))


async def _serve_shared(files: list[str], host: str, port: int, name: str,
                        args: argparse.Namespace) -> tuple[asyncio.subprocess.Process, dict[str, str]]:
    """``serve FILES --shared --server-name NAME`` as a child process; returns it and its devices'
    endpoints once it serves."""
    cmd = [sys.executable, "-m", "opcua_skills.cli", "serve", *files, "--shared", "--server-name", name,
           "--host", host, "--port", str(port)]
    if args.secure:
        cmd.append("--secure")
    if args.state_dir:
        cmd += ["--state-dir", str(args.state_dir)]
    proc = await asyncio.create_subprocess_exec(*cmd, stdout=asyncio.subprocess.PIPE)
    assert proc.stdout is not None
    served: dict[str, str] = {}
    while True:
        line = (await proc.stdout.readline()).decode()
        if not line:
            raise UsageError(f"serving {', '.join(Path(f).name for f in files)} failed (exit {await proc.wait()})")
        sys.stdout.write(line)
        name, sep, endpoint = line.rstrip("\n").partition(" at ")
        if sep and not line.startswith(" "):
            served[name] = endpoint
        if line.startswith("serving"):
            return proc, served


async def _stop_process(proc: asyncio.subprocess.Process) -> None:
    if proc.returncode is None:
        proc.terminate()
    try:
        await asyncio.wait_for(proc.wait(), 30)
    except TimeoutError:
        proc.kill()
        await proc.wait()


def cmd_demo(args: argparse.Namespace) -> int:
    """The paper's cell, end to end (see opcua_skills/demo.py)."""
    from .demo import CELL_FILE, DemoOptions, main

    web = bool(args.web or args.interactive)  # a person answers: no limit unless one is asked for
    options = DemoOptions(cell=Path(args.cell) if args.cell else CELL_FILE, realtime=args.realtime,
                          interactive=args.interactive, fault=not args.no_fault, gui=args.gui,
                          trace=Path(args.trace) if args.trace else None, output=Path(args.output),
                          live=not args.no_live and not args.web, secure=args.secure,
                          timeout=args.timeout if args.timeout is not None else None if web else 120.0,
                          operator_timeout=args.operator_timeout, state_dir=args.state_dir)
    options.groot2, options.btlog = groot2_options(args)
    if args.web:
        options.web = web_options(args)
        if args.secure:  # the page's logins: the users of `opcua-skills user add` (the demo's own are temporary)
            from .security.config import SecurityConfig
            from .security.users import UserStore

            security_commands.apply_state_dir(args)
            options.web.users = UserStore(SecurityConfig().users_path)
    return main(options)


def web_options(args: argparse.Namespace) -> WebOptions:
    """``--web``: the dashboard at ``--host``/``--port``, kept serving after the task until Ctrl-C
    (an Operator may restart the task there)."""
    import math

    from .web.command import check_host
    from .web.serve import WebOptions

    ensure_ports_free([(args.host, args.port)])
    return WebOptions(host=args.host, port=args.port, allow_remote=check_host(args.host), linger_s=math.inf)


def _web_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--web", action="store_true", help="serve the dashboard; the operator answers on the page, "
                   "which stays after the task (an Operator may restart it there) until Ctrl-C")
    p.add_argument("--host", default="127.0.0.1", help="with --web: address to bind (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=8080, help="with --web: port (default 8080; 0: the OS chooses)")


def cmd_dashboard(args: argparse.Namespace) -> int:
    """The dashboard of devices served elsewhere (see opcua_skills/web/command.py)."""
    from .security.users import UserStore
    from .web.command import check_host, dashboard_main
    from .web.serve import WebOptions

    security = client_security(args)
    users = UserStore(Path(args.users) if args.users else security.users_path) if security.secure else None
    endpoints = need_endpoints(args)
    if args.cell:
        checked_cell(args.cell)  # a bad cell file fails here, with its line, before anything is served
    ensure_ports_free([(args.host, args.port)])
    return dashboard_main(endpoints, args.discovery, WebOptions(host=args.host, port=args.port,
                          allow_remote=check_host(args.host), users=users, cell=args.cell), {"security": security})


def cmd_cell_run(args: argparse.Namespace) -> int:
    """Run a cell's task on devices that are already served (``cell up``, docker compose, ...)."""
    from .client.cell import CellRunOptions, TaskError, run_cell
    from .client.goals import GoalError

    cell, _specs = checked_cell(args.cell)
    endpoints = gather_endpoints(args, cell)
    if not endpoints:
        raise UsageError(f"no endpoints for cell {cell.cell}: give --endpoint or --endpoints-file, or ports in "
                         "the cell file")
    groot2, btlog = groot2_options(args)

    security = client_security(args, cell.secure)
    web = web_options(args) if args.web else None
    if web is not None and security.secure:  # the page's logins: the cell's users, as the servers have them
        from .security.users import UserStore

        web.users = UserStore(security.users_path)

    async def main(stop: asyncio.Event) -> int:
        options = CellRunOptions(operator_value=args.operator_value, live=not args.no_live and web is None,
                                 interactive=args.operator_value is None and web is None and sys.stdin.isatty(),
                                 operator_timeout=args.operator_timeout, timeout=args.timeout,
                                 output=Path(args.output), security=security, stop=stop, web=web,
                                 groot2=groot2, btlog=btlog, grace=args.grace, adopt=True)
        outcome = await run_cell(endpoints, cell, args.cell, options)
        print(outcome.text())
        for f in outcome.files:
            print(f"wrote {f}")
        return 130 if outcome.interrupted else 0 if outcome.ok else 1

    try:
        return asyncio.run(run_until_signalled(main))
    except GoalError as exc:
        print(f"error: {args.cell}: {exc}", file=sys.stderr)
        return exc.exit_code
    except TaskError as exc:
        print(f"error: {args.cell}: {exc}", file=sys.stderr)
        return 2
    except (ConnectionError, OSError, TimeoutError) as exc:
        print(f"error: {exc} (are the cell's devices served? `opcua-skills cell up {args.cell}`)", file=sys.stderr)
        return 1


def cmd_journal(args: argparse.Namespace) -> int:
    """Print a device's journal of skill transitions (server/journal.py) readably or as JSON."""
    from .server.journal import format_line, read_journal

    try:
        lines = list(read_journal(args.file))
    except OSError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for line in lines:  # warn about every unreadable line, whatever is shown
        if line.entry is None:
            what = "not JSON" if line.raw.rstrip().endswith("}") else "cut short (a crash while writing?)"
            print(f"warning: {args.file}:{line.number}: unreadable line, {what}: {line.raw[:80]!r}", file=sys.stderr)
    entries = [ln.entry for ln in lines if ln.entry is not None
               and (args.skill is None or ln.entry.get("skill") == args.skill)]
    if args.skill is not None and not entries:
        skills = sorted({str(ln.entry.get("skill")) for ln in lines if ln.entry is not None and ln.entry.get("skill")})
        print(f"error: no skill {args.skill} in this journal; skills: {', '.join(skills) or 'none'}", file=sys.stderr)
        return 1
    if args.tail is not None:
        entries = entries[-args.tail:] if args.tail > 0 else []
    for entry in entries:
        print(json.dumps(entry) if args.json else format_line(entry))
    return 0


def cmd_schema(args: argparse.Namespace) -> int:
    print(json.dumps(DeviceSpec.json_schema(), indent=2))
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    """Check device and cell files (a directory: every YAML file in it) as ``serve`` and
    ``cell up`` would; report each file, errors as ``file:line: reason``; exit 2 if any failed."""
    files: list[Path] = []
    for given in map(Path, args.files):
        files += sorted([*given.glob("*.yaml"), *given.glob("*.yml")]) if given.is_dir() else [given]
    if not files:
        raise UsageError(f"no YAML files in {', '.join(args.files)}")
    failed = 0
    for path in files:
        try:
            if is_cell_file(path):
                cell, specs = checked_cell(path)
                task = (f"goals {', '.join(cell.task.goals)}" if cell.task.goals
                        else f"tree {cell.task.tree}" if cell.task.tree else "no task")
                print(f"{path}: cell {cell.cell}: {', '.join(s.device for s in specs)}; {task} - ok")
            else:
                spec = checked_device(path)
                print(f"{path}: {spec.device}: {len(spec.skills)} skills, {len(spec.conditions)} conditions - ok")
        except SpecError as exc:
            print(f"error: {exc}", file=sys.stderr)
            failed += 1
    return 2 if failed else 0


def cmd_nodeset(args: argparse.Namespace) -> int:
    from .server.typemodel import NODESET_PATH, main

    return main([str(args.output or NODESET_PATH)])


def cmd_browse(args: argparse.Namespace) -> int:
    from .client.commands import browse_main
    from .client.endpoints import check_endpoint

    try:
        args.endpoint = [check_endpoint(e) for e in args.endpoints]
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    return browse_main(need_endpoints(args), args.discovery, args.json, client_security(args))


def cmd_discovery(args: argparse.Namespace) -> int:
    from .client.commands import discovery_main

    return discovery_main(args.host, args.port)


def cmd_run(args: argparse.Namespace) -> int:
    from .client.commands import run_main

    if bool(args.tree) == bool(args.goal):
        raise UsageError("give a tree file or --goal (not both)")
    endpoints = need_endpoints(args)
    groot2, btlog = groot2_options(args)
    try:
        return run_main(args.tree, endpoints, args.discovery, live=not args.quiet, timeout=args.timeout,
                        goals=args.goal, dataflow=args.dataflow, security=client_security(args),
                        operator_value=args.operator_value, output=args.output, groot2=groot2, btlog=btlog,
                        grace=args.grace)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


def cmd_plan(args: argparse.Namespace) -> int:
    from .client.commands import plan_main

    endpoints = need_endpoints(args)
    try:
        return plan_main(args.goal, endpoints, args.discovery, args.output, args.dataflow,
                         client_security(args))
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


def _endpoint_args(p: argparse.ArgumentParser, discovery: bool = True) -> None:
    p.add_argument("--endpoint", action="append", default=[], metavar="URL",
                   help="a device server, opc.tcp://host:port/ (repeatable)")
    p.add_argument("--endpoints-file", metavar="FILE", help="the endpoints in FILE (one a line; `cell up` writes it)")
    if discovery:
        p.add_argument("--discovery", metavar="URL", help="also every server registered with this discovery server")


def _operator_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--operator-value", type=float, metavar="V", help="answer every operator panel's request "
                   "with V (default: ask at the prompt, or wait for the dashboard or any OPC UA client)")
    p.add_argument("--operator-timeout", type=float, metavar="S", help="cancel an operator request that nobody "
                   "answered within S seconds (default: wait)")


def _grace_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--grace", type=float, default=5.0, metavar="S",
                   help="wait S seconds for a device that drops out before the task fails (default 5; 0: fail at "
                   "once); skills an earlier run left running are adopted or halted either way")


def _groot2_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--groot2", type=int, nargs="?", const=1667, metavar="PORT", help="serve the live tree to "
                   "Groot2 on PORT and PORT+1 (default 1667; 0: ports the OS picks); needs the groot2 extra")
    p.add_argument("--btlog", type=Path, metavar="FILE.btlog", help="record the run for Groot2's replay")


def groot2_options(args: argparse.Namespace) -> tuple[int | None, Path | None]:
    """``--groot2`` and ``--btlog``, checked: UsageError names what is wrong."""
    if args.btlog is not None and args.btlog.suffix != ".btlog":
        raise UsageError(f"--btlog {args.btlog}: the file must end in .btlog (Groot2 opens only those)")
    if args.groot2 is not None:
        if not 0 <= args.groot2 <= 65534:
            raise UsageError(f"--groot2 {args.groot2}: a port from 0 to 65534 (it uses the next one too)")
        try:
            import msgpack  # noqa: F401
            import zmq  # noqa: F401
        except ImportError:
            raise UsageError("--groot2 needs pyzmq and msgpack: pip install 'opcua-skills[groot2]'") from None
    return args.groot2, args.btlog


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="opcua-skills", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("-v", "--verbose", action="store_true", help="log more (and show tracebacks)")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("serve", help="serve device files over OPC UA")
    p.add_argument("devices", nargs="+", help="device files (YAML)")
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=DEFAULT_SERVE_PORT,
                   help=f"first port (0: let the OS choose; default {DEFAULT_SERVE_PORT})")
    p.add_argument("--shared", action="store_true", help="all devices on one server")
    p.add_argument("--server-name", default="Devices", metavar="NAME", help="with --shared: the server's "
                   "application name (urn:opcua-skills:NAME, its certificate's folder; default Devices)")
    p.add_argument("--register", metavar="URL", help="register with this discovery server")
    add_server_args(p)
    p.set_defaults(fn=cmd_serve)

    p = sub.add_parser("journal", help="print a device's journal of skill transitions")
    p.add_argument("file", help="journal file, e.g. ~/.local/state/opcua-skills/Axis/journal.jsonl")
    p.add_argument("--json", action="store_true", help="one JSON object per line")
    p.add_argument("--skill", metavar="S", help="only this skill's lines")
    p.add_argument("--tail", type=int, metavar="N", help="only the last N lines")
    p.set_defaults(fn=cmd_journal)

    p = sub.add_parser("demo", help="run the paper's cell: four devices, the orchestrator, the task")
    p.add_argument("--realtime", action="store_true", help="simulate in real time (default: accelerated)")
    p.add_argument("--interactive", action="store_true", help="type the axis target at the prompt")
    p.add_argument("--no-fault", action="store_true", help="do not inject the axis fault")
    p.add_argument("--gui", action="store_true", help="show pybullet's window (needs a display)")
    p.add_argument("--trace", metavar="FILE", help="write the tick trace as JSON lines")
    _groot2_args(p)
    p.add_argument("--output", default="demo-output", help="folder for the final tree (DOT, XML)")
    p.add_argument("--no-live", action="store_true", help="no live tree view, only the summary")
    p.add_argument("--cell", help="another cell file (default: the paper's module)")
    p.add_argument("--timeout", type=float, metavar="S", help="halt the task and fail after S seconds (default "
                   "120; with --web or --interactive: no limit)")
    p.add_argument("--operator-timeout", type=float, metavar="S", help="with --web or --interactive: cancel the "
                   "operator's request after S seconds without an answer (default: wait)")
    _web_args(p)
    p.add_argument("--secure", action="store_true", help="secure mode; users and certificates in a temporary "
                   "state folder unless --state-dir is given")
    p.add_argument("--state-dir", metavar="DIR", help="state root for --secure (users, certificates, journals)")
    p.set_defaults(fn=cmd_demo)

    p = sub.add_parser("dashboard", help="the live dashboard and operator panel of running devices")
    _endpoint_args(p)
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=8080, help="port (default 8080; 0: the OS chooses)")
    p.add_argument("--users", metavar="FILE", help="with --secure: who may log in on the page (default: the "
                   "cell's users file, as the servers use it)")
    p.add_argument("--cell", metavar="FILE", help="the cell file of the devices: the page shows a rendered picture "
                   "of the cell (its device files' models, posed from the state the servers publish)")
    add_client_args(p)
    p.set_defaults(fn=cmd_dashboard)

    p = sub.add_parser("cell", help="serve a cell's devices (up), run its task (run)")
    cell_sub = p.add_subparsers(dest="cell_command", required=True, metavar="ACTION")
    up = cell_sub.add_parser("up", help="serve every device of a cell file (no task)")
    up.add_argument("cell", help="cell file, e.g. devices/cell.yaml")
    up.add_argument("--host", default=None, help="address to bind (default: the cell file's, 127.0.0.1)")
    up.add_argument("--free-ports", action="store_true", help="let the OS choose the ports")
    up.add_argument("--endpoints-file", metavar="FILE", help="write the endpoints here (default <Cell>.endpoints "
                    "in the current folder; removed on stop)")
    up.add_argument("--shared", action="store_true", help="every device on one server (the first device's "
                    "port): one address space, one connection for the orchestrator")
    up.add_argument("--processes", type=int, default=1, metavar="N", help="spread the devices over N processes, "
                    "one shared server each, on the ports of each group's first device (default 1)")
    add_server_args(up)
    up.set_defaults(fn=cmd_cell_up)
    run = cell_sub.add_parser("run", help="run a cell's task on devices served elsewhere")
    run.add_argument("cell", help="cell file, e.g. devices/cell.yaml")
    run.add_argument("--endpoint", action="append", metavar="URL", help="a device server (repeat; default: "
                     "--endpoints-file, else <Cell>.endpoints here, $OPCUA_SKILLS_ENDPOINTS, the cell file's ports)")
    run.add_argument("--endpoints-file", metavar="FILE", help="the endpoints `cell up` wrote")
    _operator_args(run)
    run.add_argument("--timeout", type=float, default=3600.0, metavar="S",
                     help="halt the task and fail after S seconds (default 3600)")
    run.add_argument("--output", default="cell-output", help="folder for the final tree (DOT, XML)")
    run.add_argument("--no-live", action="store_true", help="no live tree view, only the outcome")
    _groot2_args(run)
    _grace_arg(run)
    _web_args(run)
    add_client_args(run)
    run.set_defaults(fn=cmd_cell_run)
    from .containers.command import add_compose_parser

    add_compose_parser(cell_sub)

    p = sub.add_parser("schema", help="print the JSON Schema of device files")
    p.set_defaults(fn=cmd_schema)

    p = sub.add_parser("check", help="check device and cell files as serve would (a folder: every YAML file in it)")
    p.add_argument("files", nargs="+", metavar="FILE", help="device or cell files, or folders")
    p.set_defaults(fn=cmd_check)

    p = sub.add_parser("nodeset", help="regenerate the NodeSet2 XML of the type model")
    p.add_argument("--output", type=Path)
    p.set_defaults(fn=cmd_nodeset)
    p = sub.add_parser("browse", help="show what OPC UA skill servers offer")
    p.add_argument("endpoints", nargs="*", metavar="URL", help="opc.tcp://host:port/ endpoints")
    p.add_argument("--endpoints-file", metavar="FILE", help="the endpoints in FILE (one a line; `cell up` writes it)")
    p.add_argument("--discovery", metavar="URL", help="also every server registered with this discovery server")
    p.add_argument("--json", action="store_true", help="print JSON")
    add_client_args(p)
    p.set_defaults(fn=cmd_browse)

    p = sub.add_parser("discovery", help="run a discovery server (LDS) that devices register with")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=DEFAULT_DISCOVERY_PORT,
                   help=f"port (default {DEFAULT_DISCOVERY_PORT}, OPC UA's discovery port)")
    p.set_defaults(fn=cmd_discovery)

    p = sub.add_parser("plan", help="compose a tree by backchaining from goal predicates")
    p.add_argument("--goal", action="append", required=True, help="goal predicate, highest priority first "
                   "(repeat), e.g. axis.at_target, or a condition as Device.Condition")
    _endpoint_args(p)
    p.add_argument("--dataflow", action="append", default=[], metavar="DEV.SKILL.RESULT=DEV.SKILL.PARAM",
                   help="a result that feeds a parameter through the blackboard (repeatable)")
    p.add_argument("--output", default="plan-output", help="folder for plan.dot and plan.xml")
    add_client_args(p)
    p.set_defaults(fn=cmd_plan)

    p = sub.add_parser("run", help="run a BehaviorTree.CPP XML tree of remote skills, or plan one with --goal")
    p.add_argument("tree", nargs="?", help="tree file (XML), e.g. plan-output/plan.xml")
    p.add_argument("--goal", action="append", default=[], help="plan from these goal predicates instead (repeat)")
    p.add_argument("--dataflow", action="append", default=[], metavar="DEV.SKILL.RESULT=DEV.SKILL.PARAM",
                   help="with --goal: a result that feeds a parameter (repeatable)")
    _endpoint_args(p)
    _operator_args(p)
    p.add_argument("--timeout", type=float, help="halt and fail after this many seconds")
    p.add_argument("--output", metavar="DIR", help="also write the final tree to DIR/run-tree.dot and .xml")
    p.add_argument("--quiet", action="store_true", help="no live tree, only the outcome")
    _groot2_args(p)
    _grace_arg(p)
    add_client_args(p)
    p.set_defaults(fn=cmd_run)

    security_commands.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    if not args.verbose:
        _quiet_asyncua()
    try:
        return int(args.fn(args))
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except (UsageError, SpecError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except PortInUse as exc:
        print(f"error: {exc.strerror}", file=sys.stderr)
        return 1
    except Exception as exc:  # the last line of defence: one line, the traceback with -v
        if args.verbose:
            raise
        print(f"error: {type(exc).__name__}: {exc} (run with -v for the traceback)", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
