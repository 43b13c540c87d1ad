"""Sessions of the dashboard: open mode (everyone is "local") or secure mode (login with roles).

Secure mode checks name and password with a verifier - ``verify(name, password) -> Role | None``,
as ``opcua_skills.security.users.UserStore`` does with the cell's users file, the same users and
roles as the OPC UA servers - and gives a random session token, sent as an HttpOnly,
SameSite=Strict cookie, that expires after ``idle_s`` seconds without a request. Anyone
logged in may press the emergency stop; an Operator (the ``COMMAND`` permission) answers,
commands skills, releases and acknowledges; an Engineer calls any device method.
"""

from __future__ import annotations

import asyncio
import secrets
import time
from dataclasses import dataclass
from typing import Protocol

from ..security.roles import Permission, Role, allows

__all__ = ["COOKIE", "Session", "Sessions", "Verifier"]

COOKIE = "opcua_skills_session"


class Verifier(Protocol):
    def verify(self, name: str, password: str) -> Role | None:
        """The user's role, or None for a wrong name or password."""


@dataclass
class Session:
    """Who is looking: the user's name and role, and when the session was last used."""

    user: str
    role: Role
    token: str = ""
    last_seen: float = 0.0

    @property
    def can_act(self) -> bool:
        """Operator and above: answers, skill commands, release and acknowledge."""
        return allows(self.role, Permission.COMMAND)

    @property
    def can_engineer(self) -> bool:
        """Engineer and above: every device method (e.g. a fault injection)."""
        return allows(self.role, Permission.CONFIGURE)

    def may(self, role: Role) -> bool:
        """True when this session's role is ``role`` or above (anyone logged in: Observer)."""
        return int(self.role) >= int(role)


LOCAL = Session("local", Role.ADMIN)


class Sessions:
    """Open mode (``verifier`` None: every request is the session ``local``) or secure mode."""

    def __init__(self, verifier: Verifier | None = None, *, idle_s: float = 1800.0, max_sessions: int = 256) -> None:
        self.verifier = verifier
        self.idle_s = idle_s
        self.max_sessions = max_sessions
        self._sessions: dict[str, Session] = {}

    @property
    def secure(self) -> bool:
        return self.verifier is not None

    async def login(self, name: str, password: str) -> Session | None:
        """A new session for a right name and password, else None (the check runs in a thread:
        password hashes are slow on purpose)."""
        assert self.verifier is not None
        role = await asyncio.to_thread(self.verifier.verify, name, password)
        if role is None:
            return None
        self._expire()
        if len(self._sessions) >= self.max_sessions:  # drop the least recently used
            oldest = min(self._sessions.values(), key=lambda s: s.last_seen)
            self._sessions.pop(oldest.token, None)
        session = Session(name, Role(role), secrets.token_urlsafe(32), time.monotonic())
        self._sessions[session.token] = session
        return session

    def logout(self, token: str | None) -> None:
        if token:
            self._sessions.pop(token, None)

    def get(self, token: str | None, *, touch: bool = True) -> Session | None:
        """The session of this cookie value (open mode: ``local``); None if unknown or expired."""
        if not self.secure:
            return LOCAL
        if not token:
            return None
        session = self._sessions.get(token)
        if session is None:
            return None
        now = time.monotonic()
        if now - session.last_seen > self.idle_s:
            self._sessions.pop(token, None)
            return None
        if touch:
            session.last_seen = now
        return session

    def _expire(self) -> None:
        now = time.monotonic()
        for token in [t for t, s in self._sessions.items() if now - s.last_seen > self.idle_s]:
            del self._sessions[token]
