"""Secure mode on a server: endpoints, certificates, users, and authorization per call and write.

asyncua authenticates but authorizes nothing per method or node, and its method handlers never see
the caller. ``secure_server`` therefore (1) offers only the Sign and SignAndEncrypt endpoints,
(2) accepts only UserName tokens, checked against the user file, (3) validates client certificates
against the trust folder, and (4) checks each method of every Call against the caller's role
before it runs (``Authorizer.call``, from ``server/sessions.py``); writes are checked by the host's
write path, which sees the user.
A refusal is BadUserAccessDenied for that item alone, and nothing changes.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Awaitable, Callable, Iterator, Sequence
from contextvars import ContextVar
from dataclasses import dataclass
from typing import Any

from asyncua import Server, ua
from asyncua.crypto.permission_rules import ADMIN_TYPES, USER_TYPES, PermissionRuleset, User, UserRole

from .config import SECURE_POLICIES, SecurityConfig
from .pki import TrustList, ensure_certificate
from .roles import Permission, Role, allows
from .users import UserStore

__all__ = ["SkillUser", "CallPermission", "Authorizer", "secure_server", "role_of", "acting_as", "current_caller"]

log = logging.getLogger(__name__)

CallPermission = Callable[[Sequence[ua.Variant]], Permission]

_caller: ContextVar[str | None] = ContextVar("opcua_skills_caller", default=None)


def current_caller() -> str | None:
    """Who made the call or write being handled now (a user name, or "anonymous"); None inside the server."""
    return _caller.get()


@contextlib.contextmanager
def acting_as(user: User | None) -> Iterator[None]:
    """Handle a request on behalf of ``user``: the journal attributes its transitions to them."""
    token = _caller.set(None if user is None else (user.name or "anonymous"))
    try:
        yield
    finally:
        _caller.reset(token)


@dataclass
class SkillUser(User):
    """asyncua's User with our role attached (``access``)."""

    access: Role | None = None


def role_of(user: User | None) -> Role | None:
    return getattr(user, "access", None)


class _UserManager:
    """asyncua's user manager: a UserName token checked against the user file; nothing else."""

    def __init__(self, store: UserStore) -> None:
        self.store = store

    def get_user(self, iserver: Any, username: str | None = None, password: str | None = None,
                 certificate: Any = None) -> User | None:
        if not username:
            return None
        role = self.store.verify(username, password)
        if role is None:
            log.warning("rejected user %r: wrong name or password", username)
            return None
        return SkillUser(role=UserRole.User, name=username, access=role)


class _Ruleset(PermissionRuleset):
    """Request types: any authenticated user may use the session services; nobody edits the model."""

    def __init__(self) -> None:
        self._allowed = {ua.NodeId(t) for t in USER_TYPES} - {ua.NodeId(t) for t in ADMIN_TYPES}

    def check_validity(self, user: User, action_type: ua.NodeId, body: Any) -> bool:
        return role_of(user) is not None and action_type in self._allowed


class Authorizer:
    """The permission each protected method and writable node needs; open mode allows everything."""

    def __init__(self) -> None:
        self.enforce = False
        self.calls: dict[ua.NodeId, CallPermission] = {}
        self.writes: dict[ua.NodeId, Permission] = {}

    def protect_call(self, method: ua.NodeId, permission: Permission | CallPermission) -> None:
        if isinstance(permission, Permission):
            fixed = permission
            self.calls[method] = lambda _args: fixed
        else:
            self.calls[method] = permission

    def protect_write(self, node: ua.NodeId, permission: Permission) -> None:
        self.writes[node] = permission

    def may_call(self, user: User | None, request: ua.CallMethodRequest) -> bool:
        if not self.enforce:
            return True
        need = self.calls.get(request.MethodId)
        permission = need(request.InputArguments or []) if need else Permission.CONFIGURE
        return self._check(user, permission, f"call {request.MethodId.to_string()}")

    def may_write(self, user: User | None, node: ua.NodeId) -> bool:
        if not self.enforce:
            return True
        return self._check(user, self.writes.get(node, Permission.CONFIGURE), f"write {node.to_string()}")

    def _check(self, user: User | None, permission: Permission, what: str) -> bool:
        if user is None or (user.role is UserRole.Admin and not isinstance(user, SkillUser)):
            return True  # the server itself (its internal session); remote users are always SkillUsers
        role = role_of(user)
        if allows(role, permission):
            return True
        log.warning("denied: %s (%s) may not %s (needs %s)", getattr(user, "name", None) or "anonymous",
                    role.label if role else "no role", what, Role(int(permission)).label)
        return False

    async def call(self, session: Any, requests: list[ua.CallMethodRequest],
                   call: Callable[[list[ua.CallMethodRequest]], Awaitable[list[ua.CallMethodResult]]]
                   ) -> list[ua.CallMethodResult]:
        """Run the requests ``session``'s user may make through ``call``; the others are refused alone."""
        refusals = [_unknown(session.aspace, r) or (None if self.may_call(session.user, r) else
                                                    ua.StatusCodes.BadUserAccessDenied) for r in requests]
        allowed = [r for r, refused in zip(requests, refusals, strict=True) if refused is None]
        with acting_as(session.user):
            done = iter(await call(allowed) if allowed else [])
        return [next(done) if refused is None else ua.CallMethodResult(StatusCode=ua.StatusCode(refused))
                for refused in refusals]


def _unknown(aspace: Any, request: ua.CallMethodRequest) -> int | None:
    """Part 4's code for a call on an unknown object or method, or of a node that is no method."""
    if request.ObjectId not in aspace:
        return ua.StatusCodes.BadNodeIdUnknown
    method = aspace.get(request.MethodId)
    if method is None or method.attributes[ua.AttributeIds.NodeClass].value.Value.Value != ua.NodeClass.Method:
        return ua.StatusCodes.BadMethodInvalid
    return None


async def secure_server(server: Server, name: str, application_uri: str, config: SecurityConfig,
                        authorizer: Authorizer) -> TrustList:
    """Turn an initialised asyncua server into a secure one (before ``start()``); returns the trust
    list, which the sessions then require of every activation.

    Sessions are then activated only over a signed channel whose own certificate is trusted
    (``SkillSession.activate``): asyncua accepts a None secure channel for discovery even when no
    None endpoint is offered, and checks only the certificate a client names in CreateSession.
    """
    own = ensure_certificate(config.own_dir(name), application_uri)
    await server.load_certificate(str(own.cert))
    await server.load_private_key(str(own.key))
    server.set_security_policy(list(SECURE_POLICIES), permission_ruleset=_Ruleset())  # type: ignore[arg-type]
    server.set_identity_tokens([ua.UserNameIdentityToken])
    server.iserver.set_user_manager(_UserManager(UserStore(config.users_path)))
    trust = TrustList(config.trust_folder)
    server.set_certificate_validator(trust)
    authorizer.enforce = True
    return trust
