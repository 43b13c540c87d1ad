"""The secure-mode command line, run as a user would: ``user``, ``trust``, ``cert``, ``serve --secure``."""

from __future__ import annotations

import json
import os
import re
import signal
import stat
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from opcua_skills.security.roles import Role
from opcua_skills.security.users import UserStore

DEVICES = Path(__file__).resolve().parents[2] / "opcua_skills" / "devices"


def cli(state: Path, *args: str, stdin: str | None = None, env: dict[str, str] | None = None,
        timeout: float = 30) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "opcua_skills", *args], input=stdin, capture_output=True,
                          text=True, timeout=timeout,
                          env={**os.environ, "OPCUA_SKILLS_STATE_DIR": str(state), **(env or {})})


@pytest.fixture
def state(tmp_path: Path) -> Path:
    return tmp_path / "state"


def test_user_add_stores_a_salted_hash_never_the_password(state: Path) -> None:
    for name in ("otto", "ulla"):
        done = cli(state, "user", "add", name, "--role", "operator", "--password-stdin", stdin="same-password\n")
        assert done.returncode == 0, done.stderr
    users = state / "users.json"
    assert stat.S_IMODE(users.stat().st_mode) == 0o600
    text = users.read_text()
    assert "same-password" not in text
    entries = json.loads(text)["users"]
    assert entries["otto"]["scrypt"] != entries["ulla"]["scrypt"], "each password has its own salt"
    assert UserStore(users).verify("otto", "same-password") is Role.OPERATOR
    listed = cli(state, "user", "list")
    assert listed.stdout.splitlines() == ["otto: Operator", "ulla: Operator"]


@pytest.mark.parametrize("args,stdin,message", [
    (["--role", "boss"], "long-enough\n", "unknown role 'boss'"),
    (["--role", "Observer"], "short\n", "at least 8 characters"),
])
def test_user_add_refuses_bad_input_and_writes_nothing(state: Path, args: list[str], stdin: str,
                                                       message: str) -> None:
    done = cli(state, "user", "add", "otto", *args, "--password-stdin", stdin=stdin)
    assert done.returncode == 2
    assert message in done.stderr
    assert not (state / "users.json").exists()


def test_user_remove(state: Path) -> None:
    cli(state, "user", "add", "otto", "--role", "Admin", "--password-stdin", stdin="long-enough\n")
    assert cli(state, "user", "remove", "otto").returncode == 0
    gone = cli(state, "user", "remove", "otto")
    assert gone.returncode == 1 and "no user otto" in gone.stderr


def test_a_corrupt_user_file_is_named_with_its_line(state: Path) -> None:
    state.mkdir(parents=True)
    (state / "users.json").write_text('{"users": {\n  "otto": }\n')
    done = cli(state, "user", "list")
    assert done.returncode == 2
    assert re.search(r"users\.json:2: not JSON", done.stderr), done.stderr


def test_cert_is_created_once_and_kept(state: Path) -> None:
    first = cli(state, "cert", "Station")
    assert first.returncode == 0, first.stderr
    path = Path(first.stdout.strip())
    der = path.read_bytes()
    again = cli(state, "cert", "Station")
    assert Path(again.stdout.strip()) == path and path.read_bytes() == der
    assert "urn:opcua-skills:Station" in first.stderr
    key = path.parent / "key.pem"
    assert stat.S_IMODE(key.stat().st_mode) == 0o600


def test_trust_add_list_remove(state: Path) -> None:
    cert = Path(cli(state, "cert", "orchestrator", "--client").stdout.strip())
    added = cli(state, "trust", "add", str(cert))
    assert added.returncode == 0 and "urn:opcua-skills:orchestrator" in added.stdout
    listed = cli(state, "trust", "list")
    assert "1 trusted" in listed.stdout and "urn:opcua-skills:orchestrator" in listed.stdout
    fingerprint = listed.stdout.splitlines()[1].split()[0]
    assert cli(state, "trust", "remove", fingerprint).returncode == 0
    assert "0 trusted" in cli(state, "trust", "list").stdout


def test_trust_add_names_a_file_that_is_no_certificate(state: Path, tmp_path: Path) -> None:
    bogus = tmp_path / "bogus.der"
    bogus.write_bytes(b"not a certificate")
    done = cli(state, "trust", "add", str(bogus))
    assert done.returncode == 2
    assert str(bogus) in done.stderr and "not a DER or PEM certificate" in done.stderr


@pytest.fixture
def secure_serve(state: Path) -> Iterator[tuple[subprocess.Popen[str], str]]:
    proc = subprocess.Popen([sys.executable, "-m", "opcua_skills", "serve", str(DEVICES / "station.yaml"),
                             "--port", "0", "--secure", "--state-dir", str(state)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    endpoint = ""
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        found = re.search(r"opc\.tcp://\S+", line)
        if found:
            endpoint = found.group(0)
            break
    assert endpoint, "serve printed no endpoint"
    try:
        yield proc, endpoint
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(10)


@pytest.mark.timeout(90)
def test_serve_secure_then_browse_as_a_user(state: Path, secure_serve: tuple[subprocess.Popen[str], str]) -> None:
    _proc, endpoint = secure_serve
    cli(state, "user", "add", "olga", "--role", "Observer", "--password-stdin", stdin="observer-pw\n")
    cli(state, "trust", "add", str(state / "Station" / "pki" / "own" / "cert.der"))
    cli(state, "trust", "add", cli(state, "cert", "orchestrator", "--client").stdout.strip())
    ok = cli(state, "browse", endpoint, "--secure", "--user", "olga", env={"OPCUA_SKILLS_PASSWORD": "observer-pw"})
    assert ok.returncode == 0, ok.stderr
    assert "skill Move" in ok.stdout or "Move" in ok.stdout
    started = time.monotonic()
    wrong = cli(state, "browse", endpoint, "--secure", "--user", "olga", env={"OPCUA_SKILLS_PASSWORD": "nope-nope"})
    assert wrong.returncode == 1 and "BadUserAccessDenied" in wrong.stderr
    assert time.monotonic() - started < 4, "a refused login ends at once, it is not retried until the timeout"
    plain = cli(state, "browse", endpoint)
    assert plain.returncode == 1 and "no endpoint without security" in plain.stderr


@pytest.mark.timeout(90)
def test_the_server_certificate_is_kept_across_restarts(state: Path) -> None:
    ders = []
    for _ in range(2):
        proc = subprocess.Popen([sys.executable, "-m", "opcua_skills", "serve", str(DEVICES / "station.yaml"),
                                 "--port", "0", "--secure", "--state-dir", str(state)],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert proc.stdout is not None
        while "serving" not in proc.stdout.readline():
            assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
        ders.append((state / "Station" / "pki" / "own" / "cert.der").read_bytes())
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(10) == 0
    assert ders[0] == ders[1]


@pytest.mark.timeout(60)
def test_secure_true_in_a_device_file_serves_securely_without_the_flag(state: Path, tmp_path: Path) -> None:
    device = tmp_path / "station.yaml"
    device.write_text((DEVICES / "station.yaml").read_text().replace("driver: testdouble", "driver: testdouble\nsecure: true"))
    assert "secure: true" in device.read_text()
    proc = subprocess.Popen([sys.executable, "-m", "opcua_skills", "serve", str(device), "--port", "0",
                             "--state-dir", str(state)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        endpoint = ""
        while not endpoint:
            line = proc.stdout.readline()
            assert line or proc.poll() is None, proc.stderr.read() if proc.stderr else ""
            found = re.search(r"opc\.tcp://\S+", line)
            endpoint = found.group(0) if found else ""
        plain = cli(state, "browse", endpoint)
        assert plain.returncode == 1 and "no endpoint without security" in plain.stderr
        assert (state / "Station" / "pki" / "own" / "cert.der").exists()
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(10)
