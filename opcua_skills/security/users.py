"""The user file of secure mode: names, roles and salted scrypt password hashes.

A JSON file (mode 0600) that every server of a cell may share; ``opcua-skills user add`` writes
it. Passwords are never stored: each entry keeps a random 16-byte salt and the scrypt digest
(n=2**14, r=8, p=1, 32 bytes; the parameters are stored beside it so they can grow later).
``verify`` spends the same scrypt work on unknown names, so timing does not tell which names exist.
A login runs scrypt (about 40 ms) once; a successful one is remembered in memory for
``remember_s`` as a keyed HMAC of name and password (never the password), so reconnects are cheap;
the memory is dropped whenever the file changes. Password checks are rate limited (by default
10 a second, in bursts of 10): a flood of logins, right or wrong, cannot stall the server's event
loop with scrypt work; a check over the limit is refused at once, and logged. Remembered logins are
not limited, so a running orchestrator reconnects even during such a flood.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import logging
import os
import secrets
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..state import state_root
from .roles import Role

__all__ = ["UserStore", "UserFileError", "default_users_file"]

log = logging.getLogger(__name__)

_SCRYPT = {"n": 2**14, "r": 8, "p": 1}
_DKLEN = 32
_NAME_CHARS = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._-@")


class UserFileError(ValueError):
    """A user file that cannot be read, or a user that cannot be added; the message names the file."""


def default_users_file() -> Path:
    return state_root() / "users.json"


@dataclass(frozen=True)
class _Entry:
    role: Role
    salt: bytes
    digest: bytes
    params: dict[str, int]


def _digest(password: str, salt: bytes, params: dict[str, int]) -> bytes:
    return hashlib.scrypt(password.encode("utf-8"), salt=salt, n=params["n"], r=params["r"], p=params["p"],
                          maxmem=64 * 1024 * 1024, dklen=_DKLEN)


class UserStore:
    """Users of one file; re-read when the file changes, so ``user add`` needs no server restart."""

    def __init__(self, path: str | os.PathLike[str] | None = None, *, remember_s: float = 600.0,
                 checks_per_s: float = 10.0, burst: int = 10) -> None:
        self.path = Path(path) if path is not None else default_users_file()
        self.remember_s = remember_s
        self.checks_per_s = checks_per_s
        self.burst = burst
        self.refused_by_limit = 0  # checks refused unhashed because of the rate limit
        self._tokens = float(burst)
        self._refilled = time.monotonic()
        self._entries: dict[str, _Entry] = {}
        self._stamp: tuple[int, int] | None = None
        self._dummy_salt = secrets.token_bytes(16)
        self._key = secrets.token_bytes(32)
        self._remembered: dict[bytes, tuple[Role, float]] = {}

    # -- reading -----------------------------------------------------------------------------

    def _load(self) -> dict[str, _Entry]:
        try:
            stat = self.path.stat()
        except FileNotFoundError:
            self._entries, self._stamp = {}, None
            return self._entries
        stamp = (stat.st_mtime_ns, stat.st_size)
        if stamp == self._stamp:
            return self._entries
        try:
            data = json.loads(self.path.read_text(encoding="utf-8"))
            entries = {
                name: _Entry(Role.parse(e["role"]), bytes.fromhex(e["salt"]), bytes.fromhex(e["scrypt"]),
                             {k: int(e[k]) for k in ("n", "r", "p")})
                for name, e in data["users"].items()
            }
        except json.JSONDecodeError as exc:
            raise UserFileError(f"{self.path}:{exc.lineno}: not JSON: {exc.msg}") from None
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise UserFileError(f"{self.path}: not a user file ({exc})") from None
        self._entries, self._stamp = entries, stamp
        self._remembered.clear()
        return entries

    def users(self) -> dict[str, Role]:
        """Every user name with its role."""
        return {name: e.role for name, e in self._load().items()}

    def verify(self, name: str | None, password: str | None) -> Role | None:
        """The user's role when the password is right, else None (same cost either way)."""
        entry = self._load().get(name or "")
        token = hmac.new(self._key, f"{name}\0{password}".encode(), hashlib.sha256).digest()
        remembered = self._remembered.get(token)
        if entry is not None and remembered is not None and remembered[1] > time.monotonic():
            return remembered[0]
        if not self._may_check():
            self.refused_by_limit += 1
            log.warning("login of %r refused unchecked: more than %g password checks a second", name,
                        self.checks_per_s)
            return None
        if entry is None or password is None:
            _digest(password or "", self._dummy_salt, _SCRYPT)
            return None
        if hmac.compare_digest(_digest(password, entry.salt, entry.params), entry.digest):
            self._remembered[token] = (entry.role, time.monotonic() + self.remember_s)
            return entry.role
        return None

    def _may_check(self) -> bool:
        """Take a token of the password-check bucket, if one is left."""
        now = time.monotonic()
        self._tokens = min(float(self.burst), self._tokens + (now - self._refilled) * self.checks_per_s)
        self._refilled = now
        if self._tokens < 1.0:
            return False
        self._tokens -= 1.0
        return True

    # -- writing -----------------------------------------------------------------------------

    def add(self, name: str, password: str, role: Role) -> None:
        """Add a user or replace one's password and role (written atomically, mode 0600)."""
        if not name or set(name) - _NAME_CHARS:
            raise UserFileError(f"{self.path}: user name {name!r}: use letters, digits and . _ - @")
        if len(password) < 8:
            raise UserFileError(f"{self.path}: the password of {name!r} needs at least 8 characters")
        raw = self._raw()
        salt = secrets.token_bytes(16)
        raw["users"][name] = {"role": role.label, "salt": salt.hex(),
                              "scrypt": _digest(password, salt, _SCRYPT).hex(), **_SCRYPT}
        self._write(raw)

    def remove(self, name: str) -> bool:
        """Remove a user; False when there was none of that name."""
        raw = self._raw()
        if raw["users"].pop(name, None) is None:
            return False
        self._write(raw)
        return True

    def _raw(self) -> dict[str, Any]:
        self._load()  # validates the file before it is changed
        if not self.path.exists():
            return {"users": {}}
        data: dict[str, Any] = json.loads(self.path.read_text(encoding="utf-8"))
        return data

    def _write(self, raw: dict[str, Any]) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
        tmp = self.path.with_name(self.path.name + ".tmp")
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(raw, f, indent=2, sort_keys=True)
            f.write("\n")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.path)
        self._stamp = None
