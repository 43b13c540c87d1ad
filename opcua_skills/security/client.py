"""Secure mode on a client: its own certificate, a user, and the servers it trusts.

The orchestrator (or any of our clients) keeps a certificate of its own under its state directory,
logs in with a UserName token, and accepts a server only when the server's certificate is in the
trust folder (or issued by one there), as a plant's IT department expects of both ends.
"""

from __future__ import annotations

from asyncua import Client, ua
from asyncua.crypto import security_policies

from .config import SecurityConfig
from .pki import TrustList, ensure_certificate

__all__ = ["secure_client", "POLICIES"]

POLICIES: dict[str, type[security_policies.SecurityPolicy]] = {
    "Basic256Sha256": security_policies.SecurityPolicyBasic256Sha256,
    "Aes128Sha256RsaOaep": security_policies.SecurityPolicyAes128Sha256RsaOaep,
    "Aes256Sha256RsaPss": security_policies.SecurityPolicyAes256Sha256RsaPss,
}


async def secure_client(client: Client, config: SecurityConfig, name: str = "orchestrator") -> None:
    """Configure ``client`` for secure mode before ``connect()``; ValueError on a bad policy or mode."""
    if config.policy not in POLICIES:
        raise ValueError(f"unknown security policy {config.policy!r}: choose one of {', '.join(POLICIES)}")
    try:
        mode = ua.MessageSecurityMode[config.mode]
    except KeyError:
        raise ValueError(f"unknown security mode {config.mode!r}: choose Sign or SignAndEncrypt") from None
    if mode is ua.MessageSecurityMode.None_:
        raise ValueError("secure mode needs Sign or SignAndEncrypt")
    client.application_uri = f"urn:opcua-skills:{name}"
    own = ensure_certificate(config.own_dir(name), client.application_uri, client=True)
    if config.user:
        client.set_user(config.user)
        client.set_password(config.password or "")
    client.certificate_validator = TrustList(config.trust_folder)
    await client.set_security(POLICIES[config.policy], str(own.cert), str(own.key), mode=mode)
