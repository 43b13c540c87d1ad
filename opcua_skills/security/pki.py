"""Certificates of secure mode: an application's own certificate, and the trust folder.

``ensure_certificate`` creates a 2048-bit RSA key and a self-signed application certificate (one
year, the application URI and host name as subject alternative names) on first start and keeps
them across restarts. ``TrustList`` is a folder of DER or PEM certificates: a peer is trusted
when its certificate is in the folder, or was issued by one that is (a CA). The folder is re-read
when it changes, so ``opcua-skills trust add`` takes effect without a restart.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import hashlib
import os
import socket
from dataclasses import dataclass
from pathlib import Path

from asyncua import ua
from asyncua.common.utils import ServiceError
from asyncua.crypto import cert_gen
from cryptography import x509
from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives.asymmetric import rsa
from cryptography.hazmat.primitives.serialization import Encoding, load_pem_private_key
from cryptography.x509.oid import ExtendedKeyUsageOID

from ..state import state_root

__all__ = ["AppCertificate", "TrustList", "ensure_certificate", "default_trust_dir", "load_certificate_file",
           "fingerprint"]


def default_trust_dir() -> Path:
    return state_root() / "pki" / "trusted"


@dataclass(frozen=True)
class AppCertificate:
    cert: Path  # DER
    key: Path  # PEM
    application_uri: str


def load_certificate_file(path: str | os.PathLike[str]) -> x509.Certificate:
    """A DER or PEM certificate; ValueError names the file when it is neither."""
    data = Path(path).read_bytes()
    try:
        if b"-----BEGIN" in data:
            return x509.load_pem_x509_certificate(data)
        return x509.load_der_x509_certificate(data)
    except ValueError as exc:
        raise ValueError(f"{path}: not a DER or PEM certificate ({exc})") from None


def fingerprint(cert: x509.Certificate) -> str:
    """SHA-256 of the DER encoding, as colon-separated hex (what UaExpert shows as a thumbprint)."""
    digest = hashlib.sha256(cert.public_bytes(Encoding.DER)).hexdigest().upper()
    return ":".join(digest[i:i + 2] for i in range(0, len(digest), 2))


def ensure_certificate(folder: Path, application_uri: str, *, client: bool = False) -> AppCertificate:
    """The certificate and key in ``folder/own``, created when missing, expired or for another URI."""
    own = folder / "own"
    own.mkdir(parents=True, exist_ok=True, mode=0o700)
    cert_file, key_file = own / "cert.der", own / "key.pem"
    if key_file.exists() and cert_file.exists() and not _needs_new(load_certificate_file(cert_file), application_uri):
        return AppCertificate(cert_file, key_file, application_uri)  # the usual case: loading the key costs ~70 ms
    if key_file.exists():
        key = load_pem_private_key(key_file.read_bytes(), password=None)
        if not isinstance(key, rsa.RSAPrivateKey):
            raise ValueError(f"{key_file}: not an RSA private key")
    else:
        key = cert_gen.generate_private_key()
        fd = os.open(key_file, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "wb") as f:
            f.write(cert_gen.dump_private_key_as_pem(key))
    host = socket.gethostname()
    cert = cert_gen.generate_self_signed_app_certificate(
        key, application_uri, {"commonName": application_uri.rsplit(":", 1)[-1], "organizationName": "opcua-skills"},
        [x509.UniformResourceIdentifier(application_uri), x509.DNSName(host), x509.DNSName("localhost")],
        extended=[ExtendedKeyUsageOID.CLIENT_AUTH if client else ExtendedKeyUsageOID.SERVER_AUTH,
                  *([] if client else [ExtendedKeyUsageOID.CLIENT_AUTH])],
        days=365)
    cert_file.write_bytes(cert.public_bytes(Encoding.DER))
    return AppCertificate(cert_file, key_file, application_uri)


def _needs_new(cert: x509.Certificate, application_uri: str) -> bool:
    if cert.not_valid_after_utc < dt.datetime.now(dt.UTC) + dt.timedelta(days=1):
        return True
    try:
        san = cert.extensions.get_extension_for_class(x509.SubjectAlternativeName).value
    except x509.ExtensionNotFound:
        return True
    return application_uri not in san.get_values_for_type(x509.UniformResourceIdentifier)


class TrustList:
    """The trust folder, and the certificate validator that asyncua calls for every peer."""

    def __init__(self, folder: str | os.PathLike[str] | None = None) -> None:
        self.folder = Path(folder) if folder is not None else default_trust_dir()
        self._stamp: tuple[int, ...] | None = None
        self._files: dict[Path, x509.Certificate] = {}

    def _trusted_files(self) -> dict[Path, x509.Certificate]:
        """Each certificate file of the folder (.der, .pem, .crt), re-read when the folder changed;
        a file that is no certificate is ignored: a stray file must not open the door."""
        if not self.folder.is_dir():
            self._files, self._stamp = {}, None
            return {}
        files = sorted(p for p in self.folder.iterdir() if p.suffix.lower() in (".der", ".pem", ".crt"))
        stamp = tuple(p.stat().st_mtime_ns for p in files) + (len(files),)
        if stamp != self._stamp:
            loaded = {}
            for p in files:
                with contextlib.suppress(ValueError, OSError):
                    loaded[p] = load_certificate_file(p)
            self._files, self._stamp = loaded, stamp
        return self._files

    def certificates(self) -> list[x509.Certificate]:
        """The trusted certificates."""
        return list(self._trusted_files().values())

    def add(self, path: str | os.PathLike[str]) -> Path:
        """Copy a certificate into the folder under its fingerprint; returns where it went."""
        cert = load_certificate_file(path)
        self.folder.mkdir(parents=True, exist_ok=True, mode=0o700)
        dest = self.folder / (fingerprint(cert).replace(":", "")[:16].lower() + ".der")
        dest.write_bytes(cert.public_bytes(Encoding.DER))
        return dest

    def remove(self, prefix: str) -> list[Path]:
        """Remove every trusted certificate whose fingerprint starts with ``prefix``."""
        want = prefix.replace(":", "").upper()
        gone = [p for p, cert in self._trusted_files().items() if fingerprint(cert).replace(":", "").startswith(want)]
        for p in gone:
            p.unlink()
        return gone

    def trusts(self, cert: x509.Certificate) -> bool:
        """In the folder, or issued by a certificate in it; and within its validity."""
        now = dt.datetime.now(dt.UTC)
        if not cert.not_valid_before_utc <= now <= cert.not_valid_after_utc:
            return False
        der = cert.public_bytes(Encoding.DER)
        for anchor in self.certificates():
            if anchor.public_bytes(Encoding.DER) == der:
                return True
            try:
                cert.verify_directly_issued_by(anchor)
            except (ValueError, TypeError, InvalidSignature):  # not issued by it
                continue
            return True
        return False

    async def __call__(self, cert: x509.Certificate, app_description: ua.ApplicationDescription) -> None:
        """asyncua's validator hook: raise BadCertificateUntrusted unless trusted."""
        if not self.trusts(cert):
            raise ServiceError(ua.StatusCodes.BadCertificateUntrusted)
