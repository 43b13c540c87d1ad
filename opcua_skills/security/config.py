"""What secure mode needs to know: where the certificate, trust folder and user file live."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from asyncua import ua

from ..state import state_dir
from .pki import default_trust_dir
from .users import default_users_file

__all__ = ["SecurityConfig", "SECURE_POLICIES"]

# Sign and SignAndEncrypt of the three policies the README names (Secure mode); never None.
SECURE_POLICIES: tuple[ua.SecurityPolicyType, ...] = (
    ua.SecurityPolicyType.Basic256Sha256_SignAndEncrypt,
    ua.SecurityPolicyType.Basic256Sha256_Sign,
    ua.SecurityPolicyType.Aes128Sha256RsaOaep_SignAndEncrypt,
    ua.SecurityPolicyType.Aes128Sha256RsaOaep_Sign,
    ua.SecurityPolicyType.Aes256Sha256RsaPss_SignAndEncrypt,
    ua.SecurityPolicyType.Aes256Sha256RsaPss_Sign,
)


@dataclass(frozen=True)
class SecurityConfig:
    """Secure mode on or off, and its files; None picks the defaults of ``opcua_skills.state``.

    ``state_dir`` holds this application's own certificate (``<state_dir>/pki/own``);
    ``trust_dir`` the trusted peer certificates; ``users_file`` the users of the cell.
    A client also takes ``user`` and ``password`` (the orchestrator's identity).
    """

    secure: bool = False
    state_dir: Path | None = None
    trust_dir: Path | None = None
    users_file: Path | None = None
    user: str | None = None
    password: str | None = None
    policy: str = "Basic256Sha256"  # a client's choice: Basic256Sha256, Aes128Sha256RsaOaep, Aes256Sha256RsaPss
    mode: str = "SignAndEncrypt"  # or Sign

    def own_dir(self, name: str) -> Path:
        return state_dir(name, self.state_dir) / "pki"

    @property
    def trust_folder(self) -> Path:
        return self.trust_dir if self.trust_dir is not None else default_trust_dir()

    @property
    def users_path(self) -> Path:
        return self.users_file if self.users_file is not None else default_users_file()
