"""The command line of secure mode: ``--secure`` and friends, ``trust``, ``user`` and ``cert``.

``--state-dir DIR`` sets the state root for the whole command (the same as
``OPCUA_SKILLS_STATE_DIR``): the user file, the trust folder and every application's own
certificate live under it. A client's password comes from ``$OPCUA_SKILLS_PASSWORD`` or a prompt,
never from the command line, where other users of the machine could read it.
"""

from __future__ import annotations

import argparse
import getpass
import os
import sys
from collections.abc import Callable

from cryptography import x509

from .config import SecurityConfig
from .pki import TrustList, ensure_certificate, fingerprint, load_certificate_file
from .roles import Role
from .users import UserFileError, UserStore

__all__ = ["add_server_args", "add_client_args", "server_security", "client_security", "register"]


def _state_dir_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--state-dir", metavar="DIR",
                   help="state root: users.json, pki/trusted, each application's certificate and journal "
                        "(default $OPCUA_SKILLS_STATE_DIR or ~/.local/state/opcua-skills)")


def add_server_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--secure", action="store_true",
                   help="only signed and encrypted endpoints, users and roles, trusted clients")
    _state_dir_arg(p)


def add_client_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--secure", action="store_true", help="connect signed and encrypted, as --user")
    p.add_argument("--user", help="user name in secure mode (password: $OPCUA_SKILLS_PASSWORD or a prompt)")
    p.add_argument("--policy", default="Basic256Sha256",
                   choices=["Basic256Sha256", "Aes128Sha256RsaOaep", "Aes256Sha256RsaPss"])
    _state_dir_arg(p)


def apply_state_dir(args: argparse.Namespace) -> None:
    if getattr(args, "state_dir", None):
        os.environ["OPCUA_SKILLS_STATE_DIR"] = str(args.state_dir)


def server_security(args: argparse.Namespace, file_secure: bool = False) -> SecurityConfig:
    """The servers' settings: secure when ``--secure`` or the device/cell file says so."""
    apply_state_dir(args)
    return SecurityConfig(secure=bool(getattr(args, "secure", False) or file_secure))


def client_security(args: argparse.Namespace, file_secure: bool = False) -> SecurityConfig:
    """The client's settings; in secure mode it needs a user, and asks for the password if unset."""
    apply_state_dir(args)
    secure = bool(getattr(args, "secure", False) or file_secure)
    if not secure:
        return SecurityConfig()
    user = getattr(args, "user", None) or os.environ.get("OPCUA_SKILLS_USER")
    if not user:
        raise SystemExit("error: secure mode needs --user NAME (or $OPCUA_SKILLS_USER)")
    password = os.environ.get("OPCUA_SKILLS_PASSWORD")
    if password is None:
        if not sys.stdin.isatty():
            raise SystemExit("error: set $OPCUA_SKILLS_PASSWORD (no terminal to ask for the password)")
        password = getpass.getpass(f"password of {user}: ")
    return SecurityConfig(secure=True, user=user, password=password, policy=getattr(args, "policy", "Basic256Sha256"))


# -- trust, cert, user -------------------------------------------------------------------------

def cmd_trust(args: argparse.Namespace) -> int:
    apply_state_dir(args)
    trust = TrustList(args.trust_dir)
    if args.action == "add":
        for path in args.certificates:
            try:
                dest = trust.add(path)
            except (OSError, ValueError) as exc:
                print(f"error: {exc}", file=sys.stderr)
                return 2
            print(f"trusted {_describe(load_certificate_file(dest))} -> {dest}")
    elif args.action == "list":
        certs = trust.certificates()
        print(f"{trust.folder}: {len(certs)} trusted")
        for cert in certs:
            print(f"  {_describe(cert)}")
    else:
        gone = trust.remove(args.fingerprint)
        if not gone:
            print(f"error: no trusted certificate with fingerprint {args.fingerprint}", file=sys.stderr)
            return 1
        for p in gone:
            print(f"removed {p}")
    return 0


def _describe(cert: x509.Certificate) -> str:
    try:
        uris = cert.extensions.get_extension_for_class(x509.SubjectAlternativeName).value.get_values_for_type(
            x509.UniformResourceIdentifier)
    except x509.ExtensionNotFound:
        uris = []
    until = cert.not_valid_after_utc.date().isoformat()
    return f"{fingerprint(cert)[:23]}  {', '.join(uris) or cert.subject.rfc4514_string()}  (valid until {until})"


def cmd_cert(args: argparse.Namespace) -> int:
    apply_state_dir(args)
    own = ensure_certificate(SecurityConfig().own_dir(args.name), f"urn:opcua-skills:{args.name}", client=args.client)
    print(own.cert)
    print(f"  {_describe(load_certificate_file(own.cert))}", file=sys.stderr)
    return 0


def cmd_user(args: argparse.Namespace) -> int:
    apply_state_dir(args)
    store = UserStore(args.users)
    try:
        if args.action == "add":
            role = Role.parse(args.role)
            if args.password_stdin:
                password = sys.stdin.readline().rstrip("\n")
            else:
                password = getpass.getpass(f"password of {args.name}: ")
                if getpass.getpass("again: ") != password:
                    print("error: the passwords differ", file=sys.stderr)
                    return 2
            store.add(args.name, password, role)
            print(f"{args.name}: {role.label} ({store.path})")
        elif args.action == "list":
            for name, role in sorted(store.users().items()):
                print(f"{name}: {role.label}")
        else:
            if not store.remove(args.name):
                print(f"error: no user {args.name} in {store.path}", file=sys.stderr)
                return 1
            print(f"removed {args.name}")
    except (UserFileError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


def _group(sub: argparse._SubParsersAction, name: str, help: str,  # type: ignore[type-arg]
           actions: dict[str, str], common: tuple[str, str],
           fn: Callable[[argparse.Namespace], int]) -> dict[str, argparse.ArgumentParser]:
    """A command with sub-actions; each takes the option ``common`` (flag, help) and --state-dir."""
    p = sub.add_parser(name, help=help)
    group = p.add_subparsers(dest="action", required=True)
    parsers = {}
    for action, action_help in actions.items():
        a = parsers[action] = group.add_parser(action, help=action_help)
        a.add_argument(common[0], help=common[1])
        _state_dir_arg(a)
    p.set_defaults(fn=fn)
    return parsers


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``trust``, ``cert`` and ``user`` to the CLI."""
    trust = _group(sub, "trust", "the trust folder of secure mode: add, list, remove peer certificates",
                   {"add": "trust these certificates (DER or PEM)", "list": "list the trusted certificates",
                    "remove": "stop trusting the certificates with this fingerprint prefix"},
                   ("--trust-dir", "the trust folder (default <state root>/pki/trusted)"), cmd_trust)
    trust["add"].add_argument("certificates", nargs="+")
    trust["remove"].add_argument("fingerprint")

    p = sub.add_parser("cert", help="print the path of an application's own certificate (created on first use)")
    p.add_argument("name", help="the application: a device name, or orchestrator")
    p.add_argument("--client", action="store_true", help="a client certificate (the orchestrator's)")
    _state_dir_arg(p)
    p.set_defaults(fn=cmd_cert)

    user = _group(sub, "user", "the users of secure mode: add, list, remove",
                  {"add": "add a user, or change one's password and role", "list": "list the users and their roles",
                   "remove": "remove a user"},
                  ("--users", "the user file (default <state root>/users.json)"), cmd_user)
    user["add"].add_argument("name")
    user["add"].add_argument("--role", required=True, help="Observer, Operator, Engineer or Admin")
    user["add"].add_argument("--password-stdin", action="store_true", help="read the password from standard input")
    user["remove"].add_argument("name")
