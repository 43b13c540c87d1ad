"""What ``serve`` and ``cell up`` would refuse, found before anything starts (``check`` reports it).

``checked_device(path)`` is a device file that loads (``model.load_device``: its keys, types,
ranges, conditions) and that its driver can serve (``drivers.base.driver_problems``: the driver
exists, and the state variables and functions it needs are declared); ``checked_cell(path)`` is
a cell file and every device file it names, each checked so. Both raise ``SpecError``
(``file:line: reason``).
"""

from __future__ import annotations

from pathlib import Path

from .model import CellSpec, DeviceSpec, SpecError, load_cell, load_device

__all__ = ["checked_cell", "checked_device", "is_cell_file"]


def checked_device(path: str | Path) -> DeviceSpec:
    """A device file that a server can serve: its own checks, then its driver's (SpecError)."""
    from .drivers.base import driver_problems

    spec = load_device(path)
    problems = driver_problems(spec)
    if problems:
        raise SpecError("; ".join(problems), str(path), _line(path, "driver"))
    return spec


def _line(path: str | Path, key: str) -> int:
    """The line of a top-level ``key:`` in a YAML file (0: none; for file:line errors)."""
    try:
        for number, line in enumerate(Path(path).read_text(encoding="utf-8").splitlines(), 1):
            if line.startswith(f"{key}:"):
                return number
    except OSError:
        return 0
    return 0


def checked_cell(path: str | Path) -> tuple[CellSpec, list[DeviceSpec]]:
    """A cell file and its device files, each checked as ``serve`` would (SpecError)."""
    cell, specs = load_cell(path)
    base = Path(path).resolve().parent
    return cell, [checked_device(base / d.file) for d in cell.devices]


def is_cell_file(path: Path) -> bool:
    """A cell file has a top-level ``cell:`` key (a device file ``device:``)."""
    return _line(path, "cell") > 0
