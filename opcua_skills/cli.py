"""``opcua-skills``: the command line. Each sub-command is one function ``cmd_<name>``."""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import logging
import signal
import sys
from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import Any

from .model import DeviceSpec, SpecError, load_device
from .security import commands as security_commands
from .security.commands import add_client_args, add_server_args, client_security, server_security

log = logging.getLogger("opcua_skills")


def _quiet_asyncua() -> None:
    for name in ("asyncua", "asyncua.server", "asyncua.client", "asyncua.common"):
        logging.getLogger(name).setLevel(logging.ERROR)
    # a lost server makes asyncua's publish loop log a traceback; the connection reports the loss
    logging.getLogger("asyncua.client.ua_session.UaSession").setLevel(logging.CRITICAL)


async def run_until_signalled(main: Callable[[asyncio.Event], Awaitable[int]]) -> int:
    """Run ``main(stop_event)``; SIGINT/SIGTERM set the event so that main can stop cleanly."""
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        with contextlib.suppress(NotImplementedError, RuntimeError):
            loop.add_signal_handler(sig, stop.set)
    return await main(stop)


def load_specs(paths: list[str]) -> list[DeviceSpec]:
    """Load every device file, or exit with the first file's error (file:line: reason)."""
    specs = []
    for p in paths:
        try:
            specs.append(load_device(p))
        except SpecError as exc:
            print(f"error: {exc}", file=sys.stderr)
            raise SystemExit(2) from None
    return specs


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

    async def main(stop: asyncio.Event) -> int:
        shared = ServerHost("Devices", args.host, args.port, server_security(args)) if args.shared else None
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

                registrations = [asyncio.create_task(register_forever(d, args.register)) for d in devices]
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
    """Serve every device of a cell, each on its own server, without running a task."""
    from .model import load_cell

    try:
        cell, specs = load_cell(args.cell)
    except SpecError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    from .server import DeviceServer

    async def main(stop: asyncio.Event) -> int:
        devices = [DeviceServer(spec, host=args.host or entry.host, port=0 if args.free_ports else entry.port,
                                security=server_security(args, cell.secure or spec.secure))
                   for spec, entry in zip(specs, cell.devices, strict=True)]
        try:
            for d in devices:
                await d.start()
                print(describe_device(d), flush=True)
            print(f"cell {cell.cell} up; Ctrl-C stops", flush=True)
            await stop.wait()
        finally:
            for d in reversed(devices):
                await d.stop()
        print("stopped", flush=True)
        return 0

    return asyncio.run(run_until_signalled(main))


def cmd_demo(args: argparse.Namespace) -> int:
    """The paper's cell, end to end (see opcua_skills/demo.py)."""
    from .demo import CELL_FILE, DemoOptions, main

    options = DemoOptions(cell=Path(args.cell) if args.cell else CELL_FILE, realtime=args.realtime,
                          interactive=args.interactive, fault=not args.no_fault, gui=args.gui,
                          trace=Path(args.trace) if args.trace else None, output=Path(args.output),
                          live=not args.no_live and not args.web, secure=args.secure)
    if args.secure:
        security_commands.apply_state_dir(args)
    if args.web:
        import math

        from .web.command import check_host
        from .web.serve import WebOptions

        options.web = WebOptions(host=args.host, port=args.port, allow_remote=check_host(args.host), linger_s=math.inf)
        if args.secure:  # the page's logins: the cell's users, as the servers check them
            from .security.config import SecurityConfig
            from .security.users import UserStore

            options.web.users = UserStore(SecurityConfig().users_path)
    try:
        return main(options)
    except SpecError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


def cmd_dashboard(args: argparse.Namespace) -> int:
    """The dashboard of devices served elsewhere (see opcua_skills/web/command.py)."""
    from .security.users import UserStore
    from .web.command import check_host, dashboard_main
    from .web.serve import WebOptions

    security = client_security(args)
    users = UserStore(Path(args.users) if args.users else security.users_path) if security.secure else None
    return dashboard_main(args.endpoint, args.discovery, WebOptions(host=args.host, port=args.port,
                          allow_remote=check_host(args.host), users=users), {"security": security})


def cmd_cell_run(args: argparse.Namespace) -> int:
    """Run a cell's task on devices that are already served (e.g. by `cell up` or docker compose)."""
    import os

    from .demo import DemoOptions, run_cell_task
    from .model import load_cell

    try:
        cell, _specs = load_cell(args.cell)
    except SpecError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    endpoints = args.endpoint or os.environ.get("OPCUA_SKILLS_ENDPOINTS", "").replace(",", " ").split()
    if not endpoints:
        endpoints = [f"opc.tcp://{d.host}:{d.port}/" for d in cell.devices]
    options = DemoOptions(live=not args.no_live, output=Path(args.output), timeout=args.timeout,
                          interactive=args.operator_value is None and sys.stdin.isatty(),
                          security=client_security(args, cell.secure), grace=args.grace)
    if args.operator_value is not None:
        options.operator_target = args.operator_value
    outcome = asyncio.run(run_cell_task(endpoints, cell, options, simulate_operator=args.operator_value is not None,
                                        inject_faults=False))
    print(outcome.result)
    return 0 if outcome.result.ok else 1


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
    if args.tail is not None:
        entries = entries[-args.tail:] if args.tail > 0 else []
    for entry in entries:
        print(json.dumps(entry) if args.json else format_line(entry))
    return 0


def cmd_schema(args: argparse.Namespace) -> int:
    print(json.dumps(DeviceSpec.json_schema(), indent=2))
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    for spec in load_specs(args.devices):
        print(f"{spec.device}: {len(spec.skills)} skills, {len(spec.conditions)} conditions - ok")
    return 0


def cmd_nodeset(args: argparse.Namespace) -> int:
    from .server.typemodel import NODESET_PATH, main

    return main([str(args.output or NODESET_PATH)])


def cmd_browse(args: argparse.Namespace) -> int:
    from .client.commands import browse_main

    return browse_main(args.endpoints, args.discovery, args.json, client_security(args))


def cmd_discovery(args: argparse.Namespace) -> int:
    from .client.commands import discovery_main

    return discovery_main(args.host, args.port)


def cmd_run(args: argparse.Namespace) -> int:
    from .client.commands import run_main

    if bool(args.tree) == bool(args.goal):
        print("error: give a tree file or --goal (not both)", file=sys.stderr)
        return 2
    try:
        return run_main(args.tree, args.endpoint, args.discovery, live=not args.quiet, timeout=args.timeout,
                        goals=args.goal, dataflow=args.dataflow, security=client_security(args),
                        grace=args.grace)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


def cmd_plan(args: argparse.Namespace) -> int:
    from .client.commands import plan_main

    try:
        return plan_main(args.goal, args.endpoint, args.discovery, args.output, args.dataflow,
                         client_security(args))
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


def add_grace_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--grace", type=float, default=5.0, metavar="S",
                   help="wait this long for a device that drops out before the task fails (default 5 s; 0: "
                   "fail at once); skills left running by an earlier run are adopted or halted either way")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="opcua-skills", description=__doc__)
    parser.add_argument("-v", "--verbose", action="store_true", help="log more")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("serve", help="serve device files over OPC UA")
    p.add_argument("devices", nargs="+", help="device files (YAML)")
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=4840, help="first port (0: let the OS choose; default 4840)")
    p.add_argument("--shared", action="store_true", help="all devices on one server")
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
    p.add_argument("--output", default="demo-output", help="folder for the final tree (DOT, XML)")
    p.add_argument("--no-live", action="store_true", help="no live tree view, only the summary")
    p.add_argument("--cell", help="another cell file (default: the paper's module)")
    p.add_argument("--web", action="store_true", help="serve the dashboard; the operator answers on the page")
    p.add_argument("--host", default="127.0.0.1", help="with --web: address to bind (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=8080, help="with --web: port (default 8080; 0: the OS chooses)")
    add_server_args(p)
    p.set_defaults(fn=cmd_demo)

    p = sub.add_parser("dashboard", help="the live dashboard and operator panel of running devices")
    p.add_argument("--endpoint", action="append", default=[], help="device server (repeatable)")
    p.add_argument("--discovery", metavar="URL", help="also the servers registered here (followed)")
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=8080, help="port (default 8080; 0: the OS chooses)")
    p.add_argument("--users", metavar="FILE", help="with --secure: who may log in on the page (default: the "
                   "cell's users file, as the servers use it)")
    add_client_args(p)
    p.set_defaults(fn=cmd_dashboard)

    p = sub.add_parser("cell", help="serve a cell's devices")
    cell_sub = p.add_subparsers(dest="cell_command", required=True)
    up = cell_sub.add_parser("up", help="serve every device of a cell file (no task)")
    up.add_argument("cell", help="cell file, e.g. devices/cell.yaml")
    up.add_argument("--host", default=None, help="address to bind (default: the cell file's, 127.0.0.1)")
    up.add_argument("--free-ports", action="store_true", help="let the OS choose the ports")
    add_server_args(up)
    up.set_defaults(fn=cmd_cell_up)
    run = cell_sub.add_parser("run", help="run a cell's task on devices served elsewhere")
    run.add_argument("cell", help="cell file, e.g. devices/cell.yaml")
    run.add_argument("--endpoint", action="append", help="a device server (repeat; default: "
                     "$OPCUA_SKILLS_ENDPOINTS, else the cell file's hosts and ports)")
    run.add_argument("--operator-value", type=float, help="answer the HMI's request with this value "
                     "(default: wait for an operator on any OPC UA client, or ask at the prompt)")
    run.add_argument("--timeout", type=float, default=3600.0)
    run.add_argument("--output", default="cell-output", help="folder for the final tree (DOT, XML)")
    run.add_argument("--no-live", action="store_true")
    add_grace_arg(run)
    add_client_args(run)
    run.set_defaults(fn=cmd_cell_run)
    from .containers.command import add_compose_parser

    add_compose_parser(cell_sub)

    p = sub.add_parser("schema", help="print the JSON Schema of device files")
    p.set_defaults(fn=cmd_schema)

    p = sub.add_parser("check", help="load device files and report errors")
    p.add_argument("devices", nargs="+")
    p.set_defaults(fn=cmd_check)

    p = sub.add_parser("nodeset", help="regenerate the NodeSet2 XML of the type model")
    p.add_argument("--output", type=Path)
    p.set_defaults(fn=cmd_nodeset)
    p = sub.add_parser("browse", help="show what OPC UA skill servers offer")
    p.add_argument("endpoints", nargs="*", help="opc.tcp:// endpoints")
    p.add_argument("--discovery", metavar="URL", help="also every server registered with this discovery server")
    p.add_argument("--json", action="store_true", help="print JSON")
    add_client_args(p)
    p.set_defaults(fn=cmd_browse)

    p = sub.add_parser("discovery", help="run a discovery server (LDS) that devices register with")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=4840)
    p.set_defaults(fn=cmd_discovery)

    p = sub.add_parser("plan", help="compose a tree by backchaining from goal predicates")
    p.add_argument("--goal", action="append", required=True, help="goal predicate, highest priority first "
                   "(repeat), e.g. axis.at_target")
    p.add_argument("--endpoint", action="append", default=[], help="device server (repeatable)")
    p.add_argument("--discovery", metavar="URL", help="find the device servers here")
    p.add_argument("--dataflow", action="append", default=[], metavar="DEV.SKILL.RESULT=DEV.SKILL.PARAM",
                   help="a result that feeds a parameter through the blackboard (repeatable)")
    p.add_argument("--output", default="plan-output", help="folder for plan.dot and plan.xml")
    add_client_args(p)
    p.set_defaults(fn=cmd_plan)

    p = sub.add_parser("run", help="run a BehaviorTree.CPP XML tree of remote skills, or plan one with --goal")
    p.add_argument("tree", nargs="?", help="tree file (XML)")
    p.add_argument("--goal", action="append", default=[], help="plan from these goal predicates instead (repeat)")
    p.add_argument("--dataflow", action="append", default=[], metavar="DEV.SKILL.RESULT=DEV.SKILL.PARAM",
                   help="with --goal: a result that feeds a parameter (repeatable)")
    p.add_argument("--endpoint", action="append", default=[], help="device server (repeatable)")
    p.add_argument("--discovery", metavar="URL", help="find the device servers here")
    p.add_argument("--timeout", type=float, help="halt and fail after this many seconds")
    p.add_argument("--quiet", action="store_true", help="no live tree, only the outcome")
    add_grace_arg(p)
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
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
