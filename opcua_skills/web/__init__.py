"""The dashboard and operator panel in the browser: an aiohttp server and static files.

``Dashboard(module)`` serves the module's live tree, devices, skills and event log, and the
operator panel, on 127.0.0.1 (see ``server.py``); ``feed.py`` coalesces the updates,
``observer.py`` reads them from the module, ``actions.py`` turns clicks into OPC UA calls,
``auth.py`` keeps the sessions of secure mode, and ``picture.py`` renders the cell (through
``render.py``, in a worker process) from the published state.
"""

from .actions import ActionRefused, Actions
from .auth import Session, Sessions, Verifier
from .feed import Feed, LogEntry
from .observer import ModuleObserver
from .server import Dashboard, is_loopback

__all__ = ["ActionRefused", "Actions", "Dashboard", "Feed", "LogEntry", "ModuleObserver", "Session", "Sessions",
           "Verifier", "is_loopback"]
