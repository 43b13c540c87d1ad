"""Sessions bound to the connection (secure channel) that created them.

asyncua 2.1.0's request processor (``server/uaprocessor.py``, ``UaProcessor``) does three things
that let one client take over another's session; ``SkillProcessor`` replaces each:

- an ActivateSession naming another connection's session attaches that session, and redirects its
  subscriptions' notifications, to the caller's connection *before* the signature and the identity
  are checked, and a refusal does not undo it. Ours checks first (Part 4 5.6.3): a session moves
  to another channel only over a signed channel of at least the security it was created with,
  whose certificate is the one the session was created with, with the session's nonce signed and
  the same user's identity validated again; only then is it attached, and nothing of it changes
  on any refusal;
- every other request runs on the connection's last session whatever AuthenticationToken it
  carries: ours runs it on the session its token names, among this connection's sessions only
  (``BadSessionIdInvalid`` otherwise), so CloseSession and every service act on the caller's own;
- earlier sessions of a connection are dropped from view but stay registered, activated or not,
  after the connection closes: ours tracks them, caps them per connection, and frees them with
  the connection (see ``SkillSession.may_outlive_connection``).

It also answers queued Publish requests with ``BadNoSubscription`` once the last subscription is
gone (asyncua leaves them unanswered), answers a session's Publish with the notice of a subscription
transferred away from it (``SkillSession.transferred``), refuses CreateSession over an unsecured channel in secure
mode, and refuses RegisterServer except on a discovery server. ``bind_sessions`` installs it.
"""

from __future__ import annotations

import asyncio
import logging
import time
from datetime import UTC, datetime
from typing import Any

from asyncua import Server, ua
from asyncua.common.utils import ServiceError
from asyncua.server.uaprocessor import UaProcessor
from asyncua.ua.ua_binary import struct_from_binary
from cryptography import x509

from .limits import add_connection_hook, peer_host, refuse_transport
from .sessions import SessionPolicy, SkillSession

__all__ = ["SkillProcessor", "bind_sessions"]

log = logging.getLogger(__name__)

_ENC = ua.ObjectIds
_CREATE = ua.NodeId(_ENC.CreateSessionRequest_Encoding_DefaultBinary)
_ACTIVATE = ua.NodeId(_ENC.ActivateSessionRequest_Encoding_DefaultBinary)
_DELETE_SUBSCRIPTIONS = ua.NodeId(_ENC.DeleteSubscriptionsRequest_Encoding_DefaultBinary)
_TRANSFER = ua.NodeId(_ENC.TransferSubscriptionsRequest_Encoding_DefaultBinary)
_PUBLISH = ua.NodeId(_ENC.PublishRequest_Encoding_DefaultBinary)
_REGISTER = {ua.NodeId(_ENC.RegisterServerRequest_Encoding_DefaultBinary),
             ua.NodeId(_ENC.RegisterServer2Request_Encoding_DefaultBinary)}
_SESSIONLESS = {ua.NodeId(_ENC.GetEndpointsRequest_Encoding_DefaultBinary),
                ua.NodeId(_ENC.FindServersRequest_Encoding_DefaultBinary),
                ua.NodeId(_ENC.CloseSecureChannelRequest_Encoding_DefaultBinary)} | _REGISTER

_NO_SECURITY = "http://opcfoundation.org/UA/SecurityPolicy#None"  # an OPN under it costs no key operation
_SECURITY_RANK = {ua.MessageSecurityMode.None_: 0, ua.MessageSecurityMode.Sign: 1,
                  ua.MessageSecurityMode.SignAndEncrypt: 2}


class SkillProcessor(UaProcessor):
    """One connection's request processor; its sessions are ``sessions``, by authentication token."""

    session: SkillSession | None
    _session_watchdog_task: asyncio.Task[None] | None

    def __init__(self, iserver: Any, transport: Any, limits: Any, policy: SessionPolicy) -> None:
        super().__init__(iserver, transport, limits)
        self.policy = policy
        self.sessions: dict[ua.NodeId, SkillSession] = {}
        self._creations = 0  # CreateSession calls on this connection (max_session_creations_per_connection)

    @property
    def _mode(self) -> ua.MessageSecurityMode:
        return self._connection.security_policy.Mode

    async def process(self, header: Any, body: Any) -> bool:
        """An OPN's certificate is checked from its clear header, before asyncua decrypts and
        verifies the message (an RSA private-key operation an untrusted peer must not buy); a
        secured OPN then spends one of its address's key operations (``max_key_operations_per_peer``)."""
        if header.MessageType == ua.MessageType.SecureOpen:
            algohdr = struct_from_binary(ua.AsymmetricAlgorithmHeader, body.copy(header.body_size))
            if (self.policy.trust is not None and not self._connection.is_open() and algohdr.SenderCertificate
                    and not self._trusted(algohdr.SenderCertificate)):
                self._refuse_untrusted()
                return False
            if algohdr.SecurityPolicyURI != _NO_SECURITY and not self.policy.key_budget.take(peer_host(self.name)):
                self._refuse_busy("secure channel")
                return False
        return await super().process(header, body)  # type: ignore[no-any-return]

    def open_secure_channel(self, algohdr: Any, seqhdr: Any, body: Any) -> None:
        """Secure mode: a signed channel only with a trusted certificate (asyncua checks none here)."""
        certificate = getattr(algohdr, "SenderCertificate", None)
        if self.policy.trust is not None and certificate and not self._trusted(certificate):
            self._refuse_untrusted()
            return
        super().open_secure_channel(algohdr, seqhdr, body)

    def _refuse_untrusted(self) -> None:
        log.warning("refused a secure channel from %s: untrusted certificate", self.name)
        refuse_transport(self._transport, ua.StatusCodes.BadCertificateUntrusted, "untrusted certificate")

    def _refuse_busy(self, what: str) -> None:
        log.warning("refused a %s from %s: its address spent its key operations (max_key_operations_per_peer)",
                    what, self.name)
        refuse_transport(self._transport, ua.StatusCodes.BadTcpServerTooBusy,
                         "too many secure channels and sessions from this address")

    async def _process_message(self, typeid: ua.NodeId, requesthdr: ua.RequestHeader, seqhdr: Any,
                               body: Any) -> bool:
        if typeid in _REGISTER and not self.policy.accept_registrations:
            raise ServiceError(ua.StatusCodes.BadServiceUnsupported)
        if typeid in _SESSIONLESS:
            return await super()._process_message(typeid, requesthdr, seqhdr, body)  # type: ignore[no-any-return]
        if typeid == _CREATE:
            return await self._create_session(typeid, requesthdr, seqhdr, body)
        if typeid == _ACTIVATE:
            return await self._activate_session(requesthdr, seqhdr, body)
        session = self.sessions.get(requesthdr.AuthenticationToken)
        if session is None:
            raise ServiceError(ua.StatusCodes.BadSessionIdInvalid)
        self.session = session
        if typeid == _PUBLISH and session.transferred and session.is_activated():
            return self._publish_transferred(session, requesthdr, seqhdr, body)
        done: bool = await super()._process_message(typeid, requesthdr, seqhdr, body)
        if typeid in (_DELETE_SUBSCRIPTIONS, _TRANSFER):
            self.answer_idle_publish_requests()
        return done

    def _publish_transferred(self, session: SkillSession, requesthdr: ua.RequestHeader, seqhdr: Any,
                             body: Any) -> bool:
        """Answer a Publish request of ``session`` with the notice of a subscription it lost."""
        params = struct_from_binary(ua.PublishParameters, body)
        results = session.acknowledge(params.SubscriptionAcknowledgements)
        notice = session.next_transferred()
        assert notice is not None
        self.session_last_activity = time.monotonic()
        session.touch()
        self._send_notice(notice, requesthdr, seqhdr, results)
        return True

    def _send_notice(self, notice: ua.PublishResult, requesthdr: ua.RequestHeader, seqhdr: Any,
                     results: list[ua.StatusCode] | None) -> None:
        notice.NotificationMessage.PublishTime = datetime.now(UTC)
        notice.Results = results or []
        response = ua.PublishResponse()
        response.Parameters = notice
        if not self._transport.is_closing():
            self.send_response(requesthdr.RequestHandle, seqhdr, response)

    def answer_queued_publish(self, session: SkillSession, notice: ua.PublishResult) -> bool:
        """Send ``notice`` in answer to a Publish request ``session`` has queued here, if it has one."""
        for request in self._publish_requests:
            if request.requesthdr.AuthenticationToken == session.auth_token:
                self._publish_requests.remove(request)
                self._send_notice(notice, request.requesthdr, request.seqhdr, request.results)
                return True
        return False

    async def _create_session(self, typeid: ua.NodeId, requesthdr: ua.RequestHeader, seqhdr: Any,
                              body: Any) -> bool:
        peer = self._connection.security_policy.peer_certificate
        if self.policy.secure:
            if self._mode is ua.MessageSecurityMode.None_ or not peer:
                log.warning("refused CreateSession over an unsecured channel from %s", self.name)
                raise ServiceError(ua.StatusCodes.BadSecurityModeRejected)
            named = struct_from_binary(ua.CreateSessionParameters, body.copy()).ClientCertificate
            if named and _first_certificate(named) != _first_certificate(peer):
                log.warning("refused CreateSession from %s: not the certificate of its channel", self.name)
                raise ServiceError(ua.StatusCodes.BadCertificateInvalid)
        limits = self.policy.limits
        self._creations += 1
        if self._creations > limits.max_session_creations_per_connection:
            log.warning("refused CreateSession from %s: %d on one connection", self.name, self._creations)
            raise ServiceError(ua.StatusCodes.BadTooManySessions)
        if self._mode is not ua.MessageSecurityMode.None_ and not self.policy.key_budget.take(peer_host(self.name)):
            log.warning("refused CreateSession from %s: its address spent its key operations", self.name)
            raise ServiceError(ua.StatusCodes.BadTcpServerTooBusy)  # the nonce would be signed
        if len(self.sessions) >= limits.max_sessions_per_connection:
            waiting = [s for s in self.sessions.values() if not s.is_activated()]
            if not waiting:
                raise ServiceError(ua.StatusCodes.BadTooManySessions)
            await waiting[0].close_session(True)  # a new CreateSession abandons the one never activated
        if len(self.policy.sessions) >= limits.max_sessions:
            raise ServiceError(ua.StatusCodes.BadTooManySessions)
        previous, watchdog = self.session, self._session_watchdog_task
        try:
            done: bool = await super()._process_message(typeid, requesthdr, seqhdr, body)
        except BaseException:
            created = self.session
            self.session = previous
            if isinstance(created, SkillSession) and created is not previous:
                await created.close_session(True)  # e.g. an untrusted client certificate
            raise
        started = self._session_watchdog_task
        if watchdog is not None and not watchdog.done() and started is not None and started is not watchdog:
            started.cancel()  # asyncua starts one per CreateSession; one per connection is enough
            self._session_watchdog_task = watchdog
        session = self.session
        assert isinstance(session, SkillSession)
        session.connection = self
        session.channel_mode = self._mode
        session.client_certificate = peer or None  # what the channel proves, not what the request names
        self.sessions[session.auth_token] = session
        if previous is not None and previous.is_activated():
            self.session = previous  # asyncua's activation watchdog judges the connection by this one
        return done

    async def _activate_session(self, requesthdr: ua.RequestHeader, seqhdr: Any, body: Any) -> bool:
        params = struct_from_binary(ua.ActivateSessionParameters, body)
        token = requesthdr.AuthenticationToken
        session = self.sessions.get(token)
        moving = session is None
        if session is None:
            found = self.iserver.lookup_external_session(token)
            if not isinstance(found, SkillSession):
                raise ServiceError(ua.StatusCodes.BadSessionIdInvalid)
            session = found
            self._check_move(session)
        self._verify_client_signature(session, params)
        peer = self._connection.security_policy.peer_certificate
        result = session.activate(params, peer, moving)  # raises, changing nothing, on any refusal
        if moving:
            self._adopt(session)
        self.session = session
        self._closing = False
        self.session_last_activity = time.monotonic()
        if self._session_watchdog_task is None or self._session_watchdog_task.done():
            self._session_watchdog_task = asyncio.create_task(self._session_watchdog_loop())
        response = ua.ActivateSessionResponse()
        response.Parameters = result
        self.send_response(requesthdr.RequestHandle, seqhdr, response)
        return True

    def _trusted(self, certificate: bytes) -> bool:
        assert self.policy.trust is not None
        try:
            return self.policy.trust.trusts(x509.load_der_x509_certificate(_first_certificate(certificate)))
        except ValueError:
            return False

    def _check_move(self, session: SkillSession) -> None:
        """May ``session`` move to this channel? Part 4 5.6.3; raises ServiceError if not."""
        peer = self._connection.security_policy.peer_certificate
        if not self.policy.secure or self._mode is ua.MessageSecurityMode.None_ or not peer:
            log.warning("refused to move a session to an unsecured channel from %s", self.name)
            raise ServiceError(ua.StatusCodes.BadSecurityModeInsufficient)
        if _SECURITY_RANK[self._mode] < _SECURITY_RANK[session.channel_mode]:
            raise ServiceError(ua.StatusCodes.BadSecurityModeInsufficient)
        if peer != session.client_certificate:
            log.warning("refused to move a session to %s: not the certificate it was created with", self.name)
            raise ServiceError(ua.StatusCodes.BadSecurityChecksFailed)

    def _verify_client_signature(self, session: SkillSession, params: ua.ActivateSessionParameters) -> None:
        policy = self._connection.security_policy
        nonce = session.nonce or b""
        data = nonce if policy.host_certificate is None else policy.host_certificate + nonce
        try:
            policy.asymmetric_cryptography.verify(data, params.ClientSignature.Signature)
        except Exception:
            log.warning("refused ActivateSession from %s: bad client signature", self.name)
            raise ServiceError(ua.StatusCodes.BadApplicationSignatureInvalid) from None

    def _adopt(self, session: SkillSession) -> None:
        """Take ``session`` (and its subscriptions' notifications) over from its old connection."""
        old = session.connection
        if old is not None:
            old.forget(session)
        session.connection = self
        self.sessions[session.auth_token] = session
        for sub in session.own_subscriptions():
            if old is not None:
                old.drop_publish_callbacks(sub.data.SubscriptionId)
            sub.pub_result_callback = self.forward_publish_response
            sub.pub_request_callback = self.get_publish_request

    def forget(self, session: SkillSession) -> None:
        """``session`` is closed or moved away: no request of this connection reaches it any more."""
        self.sessions.pop(session.auth_token, None)
        if self.session is session:
            self.session = next(iter(self.sessions.values()), None)
        self.answer_idle_publish_requests()

    def drop_publish_callbacks(self, subscription_id: int) -> None:
        self._publish_results_subs.pop(subscription_id, None)

    def wake_on_publish(self, subscription_id: int) -> None:
        """Let the next Publish request here carry what the subscription (moved here) has queued."""
        self._publish_results_subs[subscription_id] = True

    def answer_idle_publish_requests(self) -> None:
        """Part 4 5.13.5: with no subscription left, queued Publish requests get BadNoSubscription."""
        if any(s.own_subscriptions() for s in self.sessions.values()):
            return
        while self._publish_requests:
            request = self._publish_requests.popleft()
            fault = ua.ServiceFault()
            fault.ResponseHeader.ServiceResult = ua.StatusCode(ua.StatusCodes.BadNoSubscription)
            if not self._transport.is_closing():
                self.send_response(request.requesthdr.RequestHandle, request.seqhdr, fault)

    async def close(self) -> None:
        """The connection is gone: free its sessions, except those that may still move (secure mode)."""
        self._closing = True
        task = self._session_watchdog_task
        if task is not None and task is not asyncio.current_task():
            task.cancel()
        for session in list(self.sessions.values()):
            if session.may_outlive_connection():
                session.connection = None
            else:
                await session.close_session(True)
        self.sessions.clear()
        self.session = None


def _first_certificate(chain: bytes) -> bytes:
    """The leaf of a DER certificate chain (a SEQUENCE with a two-byte long-form length)."""
    if len(chain) > 4 and chain[0] == 0x30 and chain[1] == 0x82:
        return chain[:4 + int.from_bytes(chain[2:4], "big")]
    return chain


def bind_sessions(server: Server, policy: SessionPolicy) -> None:
    """Make ``server`` (before ``start()``) create ``SkillSession``s, each bound to its connection."""
    policy.install(server.iserver)

    def bind(protocol: Any) -> None:
        processor = SkillProcessor(protocol.iserver, protocol.transport, protocol.limits, policy)
        processor.set_policies(protocol.policies)
        protocol.processor = processor

    add_connection_hook(server, bind)
