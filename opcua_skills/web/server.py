"""Dashboard: the module's live page and operator panel, served by aiohttp beside the orchestrator.

::

    async with Module.connect(endpoints) as module, Dashboard(module, port=0) as dash:
        print(dash.url)                  # http://127.0.0.1:<port>/
        dash.show(tree)
        await module.run(tree)

HTTP API (JSON; the page in ``static/`` uses nothing else):

- ``GET /api/events``  server-sent events ``devices``, ``tree``, ``task``, ``alarms``, ``picture``, ``log``,
  coalesced
  (see feed.py)
- ``GET /api/state``   the current ``devices``, ``tree``, ``alarms`` and ``log`` at once
- ``GET /api/picture`` the rendered picture of the cell (PNG, the latest frame; 404 before the
  first), when the dashboard was given the cell's device files (``picture=``; see picture.py)
- ``GET /api/session`` ``{secure, user, role, can_stop, can_act, can_engineer}``;
  ``POST /api/login`` ``{name, password}``; ``POST /api/logout``
- ``POST /api/answer`` ``{device, value}``; ``POST /api/call`` ``{device, method, args}``;
  ``POST /api/skill`` ``{skill, command}``; ``POST /api/alarm`` ``{id}`` (acknowledge the OPC UA
  alarm, and confirm it once cleared, see alarms.py);
  ``POST /api/task`` ``{command: "stop" | "restart"}`` (halt the running task; run it again when
  its runner offers it: topic ``task``, see ``client/control.py``) - 403
  below the role the action needs (``rights.method_role``: anyone logged in stops, an
  Operator answers, commands, releases and acknowledges, an Engineer calls other methods), 409
  with ``{error, status}`` when the server refuses

Binds 127.0.0.1 unless ``allow_remote=True``; on loopback, requests naming another Host are
refused (DNS rebinding). POSTs must be JSON and, when the browser says where they come from
(``Origin``), come from the page itself.
"""

from __future__ import annotations

import asyncio
import contextlib
import ipaddress
import json
import logging
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from aiohttp import web
from asyncua import ua

from ..bt.core import Node
from ..client.connection import ConnectionLost
from ..client.control import RestartRefused, TaskControl
from ..client.module import Module
from ..security.roles import Role
from .actions import ActionRefused, Actions, refusal
from .alarms import AlarmList, OpcUaAlarmSource
from .auth import COOKIE, Session, Sessions, Verifier
from .feed import Feed
from .observer import ModuleObserver
from .picture import LivePicture
from .render import Placement
from .rights import method_role

__all__ = ["Dashboard", "is_loopback"]

log = logging.getLogger(__name__)

STATIC = Path(__file__).resolve().parent / "static"
_HEADERS = {
    "Content-Security-Policy": "default-src 'self'; img-src 'self' data:; frame-ancestors 'none'",
    "X-Content-Type-Options": "nosniff",
    "X-Frame-Options": "DENY",
    "Referrer-Policy": "no-referrer",
    "Cache-Control": "no-store",
}
_LOOPBACK_NAMES = {"localhost", "127.0.0.1", "::1", "[::1]"}


def is_loopback(host: str) -> bool:
    """True for localhost and loopback addresses."""
    if host in _LOOPBACK_NAMES:
        return True
    with contextlib.suppress(ValueError):
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    return False


class Dashboard:
    """The web server of one module (see the module docstring)."""

    def __init__(self, module: Module | None, *, host: str = "127.0.0.1", port: int = 8080,
                 allow_remote: bool = False, users: Verifier | None = None, session_idle_s: float = 1800.0,
                 min_interval: float = 0.033, sample_s: float = 0.01, title: str | None = None,
                 picture: Sequence[Placement] | None = None, picture_fps: float = 10.0) -> None:
        if not is_loopback(host) and not allow_remote:
            raise ValueError(f"refusing to serve the dashboard on {host!r}, which is not a loopback address; "
                             "pass allow_remote=True (--host on the command line) to serve the network")
        self.module = module
        self.host = host
        self.port = port
        self.title = title or (module.name if module is not None else "opcua-skills")
        self.feed = Feed(min_interval=min_interval)
        self.observer = ModuleObserver(module, self.feed, sample_s=sample_s)
        self.actions = Actions(module, self.feed) if module is not None else None
        self.alarms = AlarmList(lambda: self.feed.touch("alarms"))
        self._alarm_source = OpcUaAlarmSource(module, self.alarms) if module is not None else None
        self._alarms_off: Any = None
        self.task: TaskControl | None = None
        self._task_off: Any = None
        self.feed.topic("task", lambda: self.task.to_json() if self.task is not None else None)
        self.sessions = Sessions(users, idle_s=session_idle_s)
        self.picture = LivePicture(module, picture, self.feed, max_fps=picture_fps) \
            if module is not None and picture else None
        if self.picture is None:
            self.feed.topic("picture", lambda: {"available": False, "frame": 0, "covered": [], "error": None})
        self._picture_start: asyncio.Task[None] | None = None
        self._runner: web.AppRunner | None = None
        self._streams: set[asyncio.Task[Any]] = set()

    # -- lifecycle ------------------------------------------------------------------------------

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/"

    async def start(self) -> Dashboard:
        """Start serving; ``port`` 0 lets the OS choose (``url`` tells which)."""
        app = web.Application(middlewares=[self._guard], client_max_size=64 * 1024)
        app.router.add_get("/", self._index)
        app.router.add_get("/favicon.ico", self._no_icon)
        app.router.add_static("/static/", STATIC, show_index=False)
        app.router.add_get("/api/events", self._events)
        app.router.add_get("/api/state", self._state)
        app.router.add_get("/api/picture", self._picture)
        app.router.add_get("/api/session", self._session)
        app.router.add_post("/api/login", self._login)
        app.router.add_post("/api/logout", self._logout)
        app.router.add_post("/api/answer", self._answer)
        app.router.add_post("/api/call", self._call)
        app.router.add_post("/api/skill", self._skill)
        app.router.add_post("/api/alarm", self._alarm)
        app.router.add_post("/api/task", self._task)
        self.feed.topic("alarms", self.alarms.to_json)
        self.feed.topic("session", lambda: {"secure": self.sessions.secure, "title": self.title})
        self._runner = web.AppRunner(app, access_log=None, handle_signals=False)
        await self._runner.setup()
        site = web.TCPSite(self._runner, self.host, self.port, shutdown_timeout=1.0)
        await site.start()
        sockets = getattr(site._server, "sockets", None) or []
        if sockets:
            self.port = sockets[0].getsockname()[1]
        self.observer.start()
        if self._alarm_source is not None:
            self._alarms_off = self._alarm_source.start()
        if self.picture is not None:  # the worker starts in the background: the page serves meanwhile
            self._picture_start = asyncio.get_running_loop().create_task(self.picture.start(),
                                                                         name="dashboard: picture worker")
        mode = "secure (login)" if self.sessions.secure else "open"
        self.feed.add("info", "dashboard", f"serving at {self.url} ({mode} mode)")
        return self

    async def stop(self) -> None:
        """End every stream and stop serving."""
        self.feed.close()
        for task in list(self._streams):
            task.cancel()
        await self.observer.stop()
        if self._picture_start is not None:
            self._picture_start.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._picture_start
        if self.picture is not None:
            await self.picture.stop()
        if self._alarms_off is not None:
            self._alarms_off()
            self._alarms_off = None
        if self._runner is not None:
            await self._runner.cleanup()
            self._runner = None

    async def __aenter__(self) -> Dashboard:
        return await self.start()

    async def __aexit__(self, *exc: object) -> None:
        await self.stop()

    def show(self, tree: Node | None) -> None:
        """Show this tree live (the one the module runs)."""
        self.observer.show(tree)

    def offer(self, control: TaskControl) -> None:
        """Offer this task's restart on the page, as its runner allows (topic ``task``)."""
        if self._task_off is not None:
            self._task_off()
        self.task = control
        self._task_off = control.listen(lambda: self.feed.touch("task"))
        self.feed.touch("task")

    # -- plumbing -------------------------------------------------------------------------------

    @web.middleware
    async def _guard(self, request: web.Request, handler: Any) -> web.StreamResponse:
        host = (request.host or "").rsplit(":", 1)[0] if not (request.host or "").startswith("[") \
            else (request.host or "").split("]")[0] + "]"
        if is_loopback(self.host) and not is_loopback(host):
            return web.json_response({"error": f"unknown host {request.host!r}"}, status=421)
        if request.method == "POST":
            origin = request.headers.get("Origin")
            if origin is not None and origin.rstrip("/") != f"{request.scheme}://{request.host}":
                return web.json_response({"error": "cross-origin request refused"}, status=403)
            if request.content_type != "application/json":
                return web.json_response({"error": "send JSON (Content-Type: application/json)"}, status=415)
        try:
            response: web.StreamResponse = await handler(request)
        except web.HTTPException as exc:
            response = exc
        for k, v in _HEADERS.items():
            response.headers.setdefault(k, v)
        return response

    def _who(self, request: web.Request, *, touch: bool = True) -> Session | None:
        return self.sessions.get(request.cookies.get(COOKIE), touch=touch)

    def _viewer(self, request: web.Request) -> Session:
        session = self._who(request)
        if session is None:
            raise web.HTTPUnauthorized(text=json.dumps({"error": "log in first"}), content_type="application/json")
        return session

    def _actor(self, request: web.Request, role: Role = Role.OPERATOR, what: str = "act") -> Session:
        """The session, if its role is ``role`` or above; else 403 (logged as a refusal)."""
        session = self._viewer(request)
        if not session.may(role):
            self.feed.add("refusal", "dashboard", f"{session.user} ({session.role.label}) may not {what}",
                          session.user)
            raise web.HTTPForbidden(text=json.dumps({"error": f"{session.user} is an {session.role.label}: "
                                                              f"{what} needs an {role.label}"}),
                                    content_type="application/json")
        return session

    @staticmethod
    async def _body(request: web.Request) -> dict[str, Any]:
        try:
            body = await request.json()
        except (json.JSONDecodeError, UnicodeDecodeError):
            raise web.HTTPBadRequest(text=json.dumps({"error": "the body is not JSON"}),
                                     content_type="application/json") from None
        if not isinstance(body, dict):
            raise web.HTTPBadRequest(text=json.dumps({"error": "the body must be a JSON object"}),
                                     content_type="application/json")
        return body

    def _need_module(self) -> Actions:
        if self.actions is None:
            raise web.HTTPConflict(text=json.dumps({"error": "no module connected"}), content_type="application/json")
        return self.actions

    @staticmethod
    def _refused(exc: ActionRefused) -> web.Response:
        return web.json_response({"error": exc.reason, "status": exc.status}, status=exc.http)

    # -- pages ----------------------------------------------------------------------------------

    async def _index(self, request: web.Request) -> web.StreamResponse:
        return web.FileResponse(STATIC / "index.html")

    async def _no_icon(self, request: web.Request) -> web.Response:
        return web.Response(status=204)

    async def _session(self, request: web.Request) -> web.Response:
        s = self._who(request)
        return web.json_response({"secure": self.sessions.secure, "title": self.title,
                                  "user": s.user if s else None, "role": s.role.name if s else None,
                                  "can_stop": s is not None, "can_act": bool(s and s.can_act),
                                  "can_engineer": bool(s and s.can_engineer)})

    async def _login(self, request: web.Request) -> web.Response:
        if not self.sessions.secure:
            return web.json_response({"error": "open mode: no login needed"}, status=400)
        body = await self._body(request)
        name, password = str(body.get("name", "")), str(body.get("password", ""))
        session = await self.sessions.login(name, password)
        if session is None:
            await asyncio.sleep(0.3)  # slow down guessing
            self.feed.add("refusal", "dashboard", f"login refused for {name!r}")
            return web.json_response({"error": "wrong name or password"}, status=401)
        self.feed.add("info", "dashboard", f"{session.user} logged in as {session.role.label}", session.user)
        response = web.json_response({"user": session.user, "role": session.role.name, "can_act": session.can_act})
        response.set_cookie(COOKIE, session.token, httponly=True, samesite="Strict", path="/",
                            max_age=int(self.sessions.idle_s), secure=request.secure)
        return response

    async def _logout(self, request: web.Request) -> web.Response:
        s = self._who(request, touch=False)
        self.sessions.logout(request.cookies.get(COOKIE))
        if s is not None and self.sessions.secure:
            self.feed.add("info", "dashboard", f"{s.user} logged out", s.user)
        response = web.json_response({"ok": True})
        response.del_cookie(COOKIE, path="/")
        return response

    async def _state(self, request: web.Request) -> web.Response:
        self._viewer(request)
        body = {name: json.loads(topic.payload()[1]) for name, topic in self.feed.topics.items()}
        body["log"] = [e.to_json() for e in self.feed.log]
        return web.json_response(body)

    async def _picture(self, request: web.Request) -> web.Response:
        self._viewer(request)
        png = self.picture.png if self.picture is not None else None
        if png is None:
            return web.json_response({"error": "no picture rendered"}, status=404)
        return web.Response(body=png, content_type="image/png")

    async def _events(self, request: web.Request) -> web.StreamResponse:
        token = request.cookies.get(COOKIE)
        self._viewer(request)
        response = web.StreamResponse(headers={"Content-Type": "text/event-stream", "Cache-Control": "no-store",
                                               "X-Accel-Buffering": "no"})
        await response.prepare(request)
        task = asyncio.current_task()
        if task is not None:
            self._streams.add(task)
        try:
            await response.write(b"retry: 1000\n\n")
            async for event, data in self.feed.stream():
                if self.sessions.get(token, touch=False) is None:
                    await response.write(b"event: expired\ndata: {}\n\n")
                    break
                if event == "keepalive":
                    await response.write(b": keepalive\n\n")
                else:
                    await response.write(f"event: {event}\ndata: {data}\n\n".encode())
        except ConnectionResetError:
            pass
        finally:
            if task is not None:
                self._streams.discard(task)
        return response

    # -- actions --------------------------------------------------------------------------------

    async def _answer(self, request: web.Request) -> web.Response:
        who = self._actor(request)
        actions = self._need_module()
        body = await self._body(request)
        try:
            await actions.answer(who.user, str(body.get("device", "")), body.get("value"))
        except ActionRefused as exc:
            return self._refused(exc)
        return web.json_response({"ok": True})

    async def _alarm(self, request: web.Request) -> web.Response:
        who = self._actor(request, Role.OPERATOR, "acknowledge an alarm")
        body = await self._body(request)
        alarm_id = body.get("id")
        if isinstance(alarm_id, bool) or not isinstance(alarm_id, int):
            return web.json_response({"error": "id must be an alarm's number"}, status=400)
        if self._alarm_source is None:
            return web.json_response({"error": "no module connected"}, status=409)
        try:
            alarm = await self._alarm_source.acknowledge(alarm_id, who.user)
        except KeyError as exc:
            return web.json_response({"error": str(exc.args[0])}, status=404)
        except ua.UaStatusCodeError as exc:
            refused = refusal(exc)
            self.feed.add("action", "dashboard", f"alarm {alarm_id} acknowledge refused: {refused.reason}", who.user)
            return self._refused(refused)
        except ConnectionLost as exc:
            self.feed.add("action", "dashboard", f"alarm {alarm_id} acknowledge not delivered: {exc}", who.user)
            return web.json_response({"error": str(exc), "status": "BadNotConnected"}, status=503)
        self.feed.add("action", alarm.source, f"alarm acknowledged: {alarm.text}", who.user)
        return web.json_response({"ok": True})

    async def _call(self, request: web.Request) -> web.Response:
        self._viewer(request)
        actions = self._need_module()
        body = await self._body(request)
        args = body.get("args") or []
        if not isinstance(args, list):
            return web.json_response({"error": "args must be a list"}, status=400)
        device, method = str(body.get("device", "")), str(body.get("method", ""))
        try:
            role = method_role(actions.device(device), method)
        except ActionRefused as exc:
            return self._refused(exc)
        who = self._actor(request, role, f"call {device}.{method}")
        try:
            out = await actions.call(who.user, device, method, args)
        except ActionRefused as exc:
            return self._refused(exc)
        return web.json_response({"ok": True, "outputs": json.loads(json.dumps(out, default=str))})

    async def _skill(self, request: web.Request) -> web.Response:
        who = self._actor(request)
        actions = self._need_module()
        body = await self._body(request)
        try:
            await actions.command(who.user, str(body.get("skill", "")), str(body.get("command", "")))
        except ActionRefused as exc:
            return self._refused(exc)
        return web.json_response({"ok": True})

    async def _task(self, request: web.Request) -> web.Response:
        body = await self._body(request)
        command = body.get("command")
        if command not in ("restart", "stop"):
            return web.json_response({"error": 'command must be "restart" or "stop"'}, status=400)
        who = self._actor(request, Role.OPERATOR, f"{command} the task")
        if self.task is None:
            return web.json_response({"error": "no task runner here offers that"}, status=409)
        try:
            if command == "stop":
                self.task.request_stop(who.user)
            else:
                self.task.request_restart(who.user)
        except RestartRefused as exc:
            self.feed.add("refusal", self.task.name, f"{command} refused: {exc}", who.user)
            return web.json_response({"error": str(exc)}, status=409)
        what = "stop task (halt it)" if command == "stop" else "restart task (from the current state)"
        self.feed.add("action", self.task.name, what, who.user)
        return web.json_response({"ok": True})
