"""Where a device or orchestrator keeps what must survive a restart (README: Secure mode).

The state root is ``$OPCUA_SKILLS_STATE_DIR``, else ``$XDG_STATE_HOME/opcua-skills``, else
``~/.local/state/opcua-skills``. It holds what a cell shares (``users.json``, the trust folder
``pki/trusted``) and one directory per application name with what is its own (the journal of
skill transitions, the application certificate and key).
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["state_dir", "state_root"]


def state_root() -> Path:
    """The folder that holds every application's state directory and the cell's shared files."""
    if os.environ.get("OPCUA_SKILLS_STATE_DIR"):
        return Path(os.environ["OPCUA_SKILLS_STATE_DIR"])
    base = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
    return Path(base) / "opcua-skills"


def state_dir(name: str, explicit: str | os.PathLike[str] | None = None, *, create: bool = True) -> Path:
    """The state directory of application ``name`` (created with mode 0700 unless ``create`` is false)."""
    path = Path(explicit) if explicit is not None else state_root() / name
    if create:
        path.mkdir(parents=True, exist_ok=True, mode=0o700)
    return path
