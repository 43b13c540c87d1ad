"""Secure mode's one-shot provisioning of a cell in containers: certificates, trust list, users.

``python -m opcua_skills.containers.provision CELL [--server NAME ...] [--state-dir DIR]`` makes,
under the state root (the compose file's ``shared`` volume): every device's server certificate (and,
where devices share a server, that server's: ``--server NAME``, its application name), the client
certificates of the orchestrator and the healthchecks (``<root>/<name>/pki/own``), a trust list
holding all of them (``<root>/pki/trusted``), and two users with random passwords kept in
``<root>/<user>.password`` (mode 0600): ``orchestrator`` (Engineer: it writes skill parameters) and
``health`` (Observer). It is idempotent: what exists is kept (a certificate is renewed only when
it expires), so it runs before every ``up``. With ``--ready-file F`` it then writes F and waits for
SIGTERM: a compose service that stays up (``up --exit-code-from orchestrator`` would stop the cell at
the first container that exits), healthy once F exists, so the servers start after it. Users of one's own and other clients' certificates are
added with the ``user`` and ``trust`` commands against the same root.
"""

from __future__ import annotations

import argparse
import os
import secrets
import signal
import sys
from pathlib import Path

from ..model import SpecError, load_cell
from ..security.config import SecurityConfig
from ..security.pki import TrustList, ensure_certificate
from ..security.roles import Role
from ..security.users import UserFileError, UserStore
from ..state import state_root
from .compose import HEALTH_USER, ORCHESTRATOR

__all__ = ["provision", "main"]

CLIENTS = {ORCHESTRATOR: Role.ENGINEER, HEALTH_USER: Role.OBSERVER}


def provision(devices: list[str]) -> list[str]:
    """Provision the state root for these device names; returns one line per thing made or kept."""
    config, trust, users = SecurityConfig(), TrustList(), UserStore()
    report = []
    for name in [*devices, *CLIENTS]:
        own = ensure_certificate(config.own_dir(name), f"urn:opcua-skills:{name}", client=name in CLIENTS)
        trust.add(own.cert)
        report.append(f"certificate of {name}: {own.cert} (trusted)")
    for user, role in CLIENTS.items():
        secret = state_root() / f"{user}.password"
        if secret.exists() and user in users.users():
            report.append(f"user {user}: {role.label}, kept")
            continue
        password = secrets.token_urlsafe(24)
        fd = os.open(secret, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(password)
        users.add(user, password, role)
        report.append(f"user {user}: {role.label}, password in {secret}")
    return report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m opcua_skills.containers.provision",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("cell", help="the cell file")
    parser.add_argument("--state-dir", metavar="DIR", help="state root (default $OPCUA_SKILLS_STATE_DIR)")
    parser.add_argument("--ready-file", metavar="F", type=Path, help="then write F and wait for SIGTERM or SIGINT")
    parser.add_argument("--server", action="append", default=[], metavar="NAME",
                        help="the server certificate of a shared server of that application name (repeat)")
    args = parser.parse_args(argv)
    if args.state_dir:
        os.environ["OPCUA_SKILLS_STATE_DIR"] = args.state_dir
    try:
        _cell, specs = load_cell(args.cell)
        lines = provision([s.device for s in specs] + args.server)
    except (SpecError, UserFileError, OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print("\n".join(lines), flush=True)
    if args.ready_file is not None:
        stop = {signal.SIGTERM, signal.SIGINT}
        signal.pthread_sigmask(signal.SIG_BLOCK, stop)
        args.ready_file.write_text("provisioned\n", encoding="utf-8")
        signal.sigwait(stop)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
