"""``opcua-skills cell compose <cell.yaml> [--secure] [--shared | --processes N] [-o FILE]``: write a
cell's compose file."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..model import SpecError, load_cell
from .compose import IMAGE, compose_document, layout_for, render

__all__ = ["add_compose_parser", "compose_main", "compose_text"]

PROJECT = Path(__file__).resolve().parents[2]
"""The checkout this package runs from; it builds the image when it holds docker/Dockerfile."""


def compose_text(cell_file: Path, secure: bool, out_dir: Path, image: str = IMAGE,
                 processes: int | None = None) -> tuple[str, int]:
    """The compose file of a cell for writing into ``out_dir``, and its number of services;
    ``processes``: the devices on that many shared servers (None: a server per device).

    SpecError for a bad cell or device file, ValueError for a cell that cannot be composed.
    """
    cell, specs = load_cell(cell_file)
    layout = layout_for(cell_file, [cell_file.parent / d.file for d in cell.devices], out_dir,
                        PROJECT if (PROJECT / "docker" / "Dockerfile").is_file() else None)
    document = compose_document(cell, specs, layout, secure=secure, image=image, processes=processes)
    mode = (" --secure" if secure else "") + ("" if processes is None else " --shared" if processes == 1
                                              else f" --processes {processes}")
    header = (f"The cell {cell.cell}, generated from {layout.cell_source}/{layout.cell_file} by "
              f"`opcua-skills cell compose{mode}`: regenerate it after changing the cell's devices or ports.\n"
              "  docker-compose -f FILE build\n"
              "  OPERATOR_VALUE=... docker-compose -f FILE up --exit-code-from orchestrator\n"
              "  docker-compose -f FILE down        # -v also deletes the state volumes (journals, certificates)\n"
              "Host ports: <DEVICE>_PORT (default: the cell file's), bound to $OPCUA_SKILLS_PUBLISH (default 127.0.0.1).")
    return render(document, header), len(document["services"])


def compose_main(cell_file: str, secure: bool, output: str | None, image: str = IMAGE,
                 processes: int | None = None) -> int:
    try:
        text, services = compose_text(Path(cell_file), secure, Path(output).parent if output else Path.cwd(), image,
                                      processes)
    except SpecError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:
        print(f"error: {cell_file}: {exc}", file=sys.stderr)
        return 2
    if output is None:
        sys.stdout.write(text)
        return 0
    try:
        Path(output).write_text(text, encoding="utf-8")
    except OSError as exc:
        print(f"error: cannot write {output}: {exc.strerror}", file=sys.stderr)
        return 2
    print(f"{output}: {services} services")
    return 0


def add_compose_parser(cell_sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Register ``cell compose`` under the ``cell`` command."""
    p = cell_sub.add_parser("compose", help="write the compose file of a cell: a container per device, "
                            "the orchestrator running its task")
    p.add_argument("cell", help="cell file, e.g. devices/cell.yaml")
    p.add_argument("--secure", action="store_true", help="secure mode: a provisioning service makes certificates, "
                   "trust list and users; secure endpoints only")
    p.add_argument("-o", "--output", metavar="FILE", help="write here (paths in it relative to its folder; "
                   "default: standard output, paths relative to the current folder)")
    p.add_argument("--image", default=IMAGE, help=f"the image every service runs (default {IMAGE}; built from "
                   "this checkout's docker/Dockerfile when there is one)")
    placing = p.add_mutually_exclusive_group()
    placing.add_argument("--shared", action="store_true", help="every device in one service, on one server (the "
                         "first device's port), as `cell up --shared`")
    placing.add_argument("--processes", type=int, metavar="N", help="the devices in N services, one shared server "
                         "each, on the ports of each group's first device, as `cell up --processes N`")
    p.set_defaults(fn=lambda args: compose_main(args.cell, args.secure, args.output, args.image,
                                                1 if args.shared else args.processes))
