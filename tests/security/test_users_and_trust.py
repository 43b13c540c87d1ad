"""The user file and the trust folder on their own: hashes, roles, re-reading, CA-issued peers."""

from __future__ import annotations

import datetime as dt
import time
from pathlib import Path

import pytest
from cryptography import x509
from cryptography.hazmat.primitives import hashes
from cryptography.hazmat.primitives.asymmetric import rsa
from cryptography.hazmat.primitives.serialization import Encoding
from cryptography.x509.oid import NameOID

from opcua_skills.security.pki import TrustList, ensure_certificate
from opcua_skills.security.roles import Permission, Role, allows
from opcua_skills.security.users import UserFileError, UserStore


def test_roles_include_the_ones_below() -> None:
    assert allows(Role.OBSERVER, Permission.READ) and not allows(Role.OBSERVER, Permission.COMMAND)
    assert allows(Role.OPERATOR, Permission.COMMAND) and not allows(Role.OPERATOR, Permission.WRITE_PARAMETER)
    assert allows(Role.ENGINEER, Permission.CONFIGURE) and not allows(Role.ENGINEER, Permission.ADMINISTER)
    assert all(allows(Role.ADMIN, p) for p in Permission)
    assert not allows(None, Permission.READ), "anonymous holds nothing"


def test_a_changed_password_takes_effect_without_a_restart(tmp_path: Path) -> None:
    store = UserStore(tmp_path / "users.json")
    store.add("otto", "first-password", Role.OPERATOR)
    assert store.verify("otto", "first-password") is Role.OPERATOR
    assert store.verify("otto", "first-password") is Role.OPERATOR  # remembered
    UserStore(tmp_path / "users.json").add("otto", "second-password", Role.OBSERVER)  # another process
    assert store.verify("otto", "first-password") is None, "the remembered login was dropped"
    assert store.verify("otto", "second-password") is Role.OBSERVER


def test_unknown_names_and_missing_passwords_are_refused(tmp_path: Path) -> None:
    store = UserStore(tmp_path / "users.json")
    store.add("otto", "first-password", Role.OPERATOR)
    assert store.verify("nobody", "first-password") is None
    assert store.verify("otto", None) is None
    assert store.verify(None, None) is None


def test_a_user_file_of_another_shape_is_named(tmp_path: Path) -> None:
    (tmp_path / "users.json").write_text('{"users": {"otto": {"role": "Operator"}}}')
    with pytest.raises(UserFileError, match="users.json: not a user file"):
        UserStore(tmp_path / "users.json").verify("otto", "x")


def _ca_and_leaf(not_after: dt.datetime) -> tuple[x509.Certificate, x509.Certificate]:
    def name(cn: str) -> x509.Name:
        return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, cn)])

    now = dt.datetime.now(dt.UTC)
    ca_key, leaf_key = (rsa.generate_private_key(public_exponent=65537, key_size=2048) for _ in range(2))
    ca = (x509.CertificateBuilder().subject_name(name("plant CA")).issuer_name(name("plant CA"))
          .public_key(ca_key.public_key()).serial_number(1).not_valid_before(now - dt.timedelta(days=1))
          .not_valid_after(now + dt.timedelta(days=30))
          .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
          .sign(ca_key, hashes.SHA256()))
    leaf = (x509.CertificateBuilder().subject_name(name("panel")).issuer_name(ca.subject)
            .public_key(leaf_key.public_key()).serial_number(2).not_valid_before(now - dt.timedelta(days=2))
            .not_valid_after(not_after).sign(ca_key, hashes.SHA256()))
    return ca, leaf


def test_a_certificate_issued_by_a_trusted_ca_is_trusted(tmp_path: Path) -> None:
    ca, leaf = _ca_and_leaf(dt.datetime.now(dt.UTC) + dt.timedelta(days=10))
    trust = TrustList(tmp_path / "trusted")
    assert not trust.trusts(leaf)
    (tmp_path / "ca.der").write_bytes(ca.public_bytes(Encoding.DER))
    trust.add(tmp_path / "ca.der")
    assert trust.trusts(leaf)


def test_an_expired_certificate_is_not_trusted_even_from_a_trusted_ca(tmp_path: Path) -> None:
    ca, leaf = _ca_and_leaf(dt.datetime.now(dt.UTC) - dt.timedelta(days=1))
    (tmp_path / "ca.der").write_bytes(ca.public_bytes(Encoding.DER))
    trust = TrustList(tmp_path / "trusted")
    trust.add(tmp_path / "ca.der")
    assert not trust.trusts(leaf)


def test_a_stray_file_in_the_trust_folder_opens_nothing(tmp_path: Path) -> None:
    own = ensure_certificate(tmp_path / "app", "urn:opcua-skills:app")
    trust = TrustList(tmp_path / "trusted")
    trust.folder.mkdir()
    (trust.folder / "junk.der").write_bytes(b"junk")
    cert = x509.load_der_x509_certificate(own.cert.read_bytes())
    assert not trust.trusts(cert)
    trust.add(own.cert)
    assert trust.trusts(cert)


def test_a_certificate_for_another_uri_is_made_anew(tmp_path: Path) -> None:
    first = ensure_certificate(tmp_path / "app", "urn:opcua-skills:one")
    der = first.cert.read_bytes()
    assert ensure_certificate(tmp_path / "app", "urn:opcua-skills:one").cert.read_bytes() == der
    assert ensure_certificate(tmp_path / "app", "urn:opcua-skills:two").cert.read_bytes() != der


def test_a_login_flood_is_refused_unhashed_and_remembered_logins_still_pass(tmp_path: Path) -> None:
    """scrypt runs on the server's loop: beyond the rate, checks are refused at once, not queued."""
    store = UserStore(tmp_path / "users.json", checks_per_s=1.0, burst=3)
    store.add("otto", "right-password", Role.OPERATOR)
    store.add("ulla", "her-password", Role.OBSERVER)
    assert store.verify("otto", "right-password") is Role.OPERATOR  # one check, now remembered
    started = time.perf_counter()
    outcomes = [store.verify("otto", f"guess-{i}") for i in range(20)]
    elapsed = time.perf_counter() - started
    assert outcomes == [None] * 20
    assert store.refused_by_limit >= 17, "at most the burst (and what refilled meanwhile) was hashed"
    assert elapsed < 2.0, f"20 guesses took {elapsed:.2f} s: the refused ones must cost no scrypt"
    assert store.verify("otto", "right-password") is Role.OPERATOR, "a remembered login is not limited"
    assert store.verify("nobody", "x") is None
    assert store.verify("ulla", "her-password") is None, "a first login waits for the flood to pass"
    time.sleep(1.1)
    assert store.verify("ulla", "her-password") is Role.OBSERVER, "the bucket refills"
