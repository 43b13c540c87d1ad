"""Sessions that belong to their client: unguessable, owned subscriptions, quotas per client.

asyncua 2.1.0 leaves each of these to the application (read in its ``server/internal_session.py``,
``subscription_service.py`` and ``internal_subscription.py``); ``SkillSession`` replaces the
behaviour named on each line:

- authentication tokens and session ids are sequential numbers (``i=1001, 1002, ...``): ours are
  32 and 16 random bytes (opaque ByteString NodeIds);
- ``activate_session`` takes whatever identity the token carries, also for a session that moves to
  another secure channel: ``activate`` checks the channel (secure mode: signed, trusted
  certificate), the identity (on a move: the same user as before), the per-user session quota, and
  only then changes the session, so a refused activation leaves it exactly as it was;
- no subscription service checks that a subscription belongs to the caller: every service here
  acts only on the caller's own subscriptions (``BadSubscriptionIdInvalid`` otherwise), and
  TransferSubscriptions only between sessions of the same named user;
- TransferSubscriptions tells the session a subscription left nothing: ours sends it the
  StatusChangeNotification ``Good_SubscriptionTransferred`` of Part 4 5.13.7;
- Republish removes the retained message it hands out and answers an unknown one with an empty
  message: ours keeps it until acknowledged and answers ``BadMessageNotAvailable``;
- session and subscription caps are global (1000 each), so one client at the cap refuses everyone:
  ours are per connection and per user (``ServerLimits``), the global caps above every client at
  its quota; a session never activated is closed after ``activation_timeout_s``;
- a subscription publishing at once (interval 0) expires after a burst of changes between two
  Publish requests: ours lives on, and a change is not deep-copied per monitored item
  (``server/publishing.py``);
- ConditionRefresh (a method, Part 9) refreshes any subscription id it is given: ours only the
  caller's own (``BadSubscriptionIdInvalid``);
- node management (AddNodes, DeleteNodes, AddReferences, DeleteReferences) is open to asyncua's
  Admin user: ours refuses it for everyone (``BadServiceUnsupported``);
- no request has a bound on its operations: Read, Write, Browse, TranslateBrowsePathsToNodeIds, Call,
  HistoryRead and the monitored-item services refuse more than ``max_operations_per_request``
  (``BadTooManyOperations``), and long ones are handled in slices with the event loop free between.

``SessionPolicy`` is the per-server state the sessions share; ``server/channels.py`` binds sessions
to the connections that created them.
"""

from __future__ import annotations

import asyncio
import logging
import secrets
import time
from collections import Counter
from collections.abc import Awaitable, Callable, Sequence
from typing import TYPE_CHECKING, Any, Protocol, TypeVar

from asyncua import ua
from asyncua.common.utils import ServiceError, create_nonce
from asyncua.crypto.permission_rules import User, UserRole
from asyncua.server.internal_session import InternalSession, SessionState
from cryptography import x509

from .eventfilter import filter_fault
from .limits import KeyOperationBudget, ServerLimits
from .publishing import serve_subscription

if TYPE_CHECKING:
    from ..security.pki import TrustList

Call = Callable[[list[ua.CallMethodRequest]], Awaitable[list[ua.CallMethodResult]]]


class CallAuthorizer(Protocol):
    """Runs the calls ``session``'s user may make through ``call`` (``security.server.Authorizer``)."""

    async def call(self, session: Any, requests: list[ua.CallMethodRequest], call: Call
                   ) -> list[ua.CallMethodResult]: ...

__all__ = ["SessionPolicy", "SkillSession", "AnonymousUsers"]

log = logging.getLogger(__name__)

# asyncua counts activated sessions in one class attribute for the whole process and refuses the
# 1001st (``InternalSession.max_connections``): several servers in one process would share that cap.
# Our caps are per server and per client (``SessionPolicy``); the process-wide one is lifted.
InternalSession.max_connections = 2**31

_REFRESH = {ua.NodeId(ua.ObjectIds.ConditionType_ConditionRefresh), ua.NodeId(ua.ObjectIds.ConditionType_ConditionRefresh2)}
#: nodes one HistoryRead of events may name: each may scan every journal of the server
MAX_NODES_PER_HISTORY_READ_EVENTS = 16

T = TypeVar("T")
R = TypeVar("R")


class AnonymousUsers:
    """Open mode's user manager: every client is anonymous, and no user name means anything.

    Replaces asyncua's default ``PermissiveUserManager``, which makes the user name ``admin`` with any
    password an Admin (node management, writes to every attribute and every server-owned value).
    """

    def get_user(self, iserver: Any, username: str | None = None, password: str | None = None,
                 certificate: Any = None) -> User | None:
        return None if username else User(role=UserRole.User)


class SessionPolicy:
    """What the sessions of one server share: its limits, its authorizer, its trust list and registry."""

    def __init__(self, limits: ServerLimits, authorizer: CallAuthorizer) -> None:
        self.limits = limits
        self.authorizer = authorizer
        self.trust: TrustList | None = None  # secure mode: activation over a trusted, signed channel only
        self.accept_registrations = False  # RegisterServer(2): only a discovery server takes them
        self.sessions: dict[ua.NodeId, SkillSession] = {}  # by session id
        #: what each peer address may still make the server do with its private key (OPN, CreateSession)
        self.key_budget = KeyOperationBudget(limits.max_key_operations_per_peer, limits.max_key_operations)

    @property
    def secure(self) -> bool:
        return self.trust is not None

    def install(self, iserver: Any) -> None:
        """Make ``iserver`` create our sessions (its processors call ``iserver.create_session``)."""

        def create_session(name: str, user: User | None = None, external: bool = False) -> Any:
            if not external:
                return InternalSession(iserver, iserver.aspace, iserver.subscription_service, name,
                                       user=user or User(role=UserRole.Anonymous))
            return SkillSession(iserver, name, self)

        iserver.create_session = create_session

    def sessions_of(self, key: object) -> list[SkillSession]:
        return [s for s in self.sessions.values() if s.is_activated() and s.user_key() == key]


class SkillSession(InternalSession):
    """An external session: random tokens, the caller's own subscriptions only, quotas enforced."""

    state: SessionState
    user: User

    def __init__(self, iserver: Any, name: str, policy: SessionPolicy) -> None:
        super().__init__(iserver, iserver.aspace, iserver.subscription_service, name)  # not registered yet
        self.external = True
        self.policy = policy
        self.session_id = ua.NodeId(secrets.token_bytes(16), 0, ua.NodeIdType.ByteString)
        self.auth_token = ua.NodeId(secrets.token_bytes(32), 0, ua.NodeIdType.ByteString)
        self.connection: Any = None  # the channels.SkillProcessor it is bound to; None while detached
        self.client_certificate: bytes | None = None
        self.channel_mode = ua.MessageSecurityMode.None_
        self._expiry: asyncio.TimerHandle | None = None
        self._expiring: asyncio.Task[None] | None = None
        self.transferred: dict[int, ua.PublishResult] = {}  # notices of subscriptions moved away, by id
        iserver.register_external_session(self)
        policy.sessions[self.session_id] = self

    # -- identity and life cycle --------------------------------------------------------------

    def user_key(self, user: User | None = None) -> object:
        """Whom the per-user quotas count: a named user, or (anonymous) the connection."""
        name = getattr(user or self.user, "name", None)
        return ("user", name) if name else ("connection", id(self.connection))

    async def create_session(self, params: ua.CreateSessionParameters,
                             sockname: tuple[str, int] | None = None) -> ua.CreateSessionResult:
        result = await super().create_session(params, sockname)
        self._expiry = asyncio.get_running_loop().call_later(self.policy.limits.activation_timeout_s,
                                                             self._expire_unactivated)
        return result

    def _expire_unactivated(self) -> None:
        if self.state is SessionState.Created:
            log.info("closing session %s: not activated within %.1f s", self.name,
                     self.policy.limits.activation_timeout_s)
            self._expiring = asyncio.ensure_future(self.close_session(True))

    def activate(self, params: ua.ActivateSessionParameters, peer_certificate: bytes | None,
                 moving: bool) -> ua.ActivateSessionResult:
        """Activate (or re-activate, or move to the caller's channel) after every check has passed.

        Raises ServiceError with Part 4's code and changes nothing when a check fails.
        """
        if self.state is SessionState.Closed:
            raise ServiceError(ua.StatusCodes.BadSessionIdInvalid)
        if self.policy.secure:
            self._check_channel(peer_certificate)
        user = self._identify(params, peer_certificate)
        if moving and (getattr(user, "name", None) is None or user.name != getattr(self.user, "name", None)):
            log.warning("refused to move session %s to another channel: not the session's user", self.name)
            raise ServiceError(ua.StatusCodes.BadIdentityChangeNotSupported)
        key = self.user_key(user)
        others = [s for s in self.policy.sessions_of(key) if s is not self]
        if len(others) >= self.policy.limits.max_sessions_per_user:
            log.warning("refused a session: %s has %d sessions", key, len(others))
            raise ServiceError(ua.StatusCodes.BadTooManySessions)
        # every check passed: from here on the session changes
        result = ua.ActivateSessionResult()
        result.Results = [ua.StatusCode() for _ in params.ClientSoftwareCertificates]
        self.user = user
        self.nonce = create_nonce(32)
        result.ServerNonce = self.nonce
        self.state = SessionState.Activated
        if self._expiry is not None:
            self._expiry.cancel()
        self.touch()
        self._start_timeout_watchdog()
        log.info("activated session %s for %s", self.name, getattr(user, "name", None) or "anonymous")
        return result

    def activate_session(self, params: ua.ActivateSessionParameters,
                         peer_certificate: bytes | None) -> ua.ActivateSessionResult:
        return self.activate(params, peer_certificate, moving=False)

    def _check_channel(self, peer_certificate: bytes | None) -> None:
        """Secure mode: a password never travels over an unsigned channel or one we do not trust."""
        if not peer_certificate:
            log.warning("refused a session over an unsecured channel")
            raise ServiceError(ua.StatusCodes.BadSecurityModeRejected)
        assert self.policy.trust is not None
        if not self.policy.trust.trusts(x509.load_der_x509_certificate(peer_certificate)):
            raise ServiceError(ua.StatusCodes.BadCertificateUntrusted)

    def _identify(self, params: ua.ActivateSessionParameters, peer_certificate: bytes | None) -> User:
        token = params.UserIdentityToken
        if isinstance(token, ua.ExtensionObject) and token.TypeId == ua.NodeId(ua.ObjectIds.Null):
            token = ua.AnonymousIdentityToken()  # Part 4 5.6.3: a null token is anonymous
        if not isinstance(token, self.iserver.supported_tokens):
            raise ServiceError(ua.StatusCodes.BadIdentityTokenRejected)
        username = password = None
        try:
            if isinstance(token, ua.UserNameIdentityToken):
                username, password = self.iserver.decrypt_user_token(self, token)
            elif isinstance(token, ua.X509IdentityToken):
                peer_certificate = self.iserver.verify_x509_token(self, token, params.UserTokenSignature)
        except (ServiceError, ua.uaerrors.UaStatusCodeError):
            raise
        except Exception:
            raise ServiceError(ua.StatusCodes.BadIdentityTokenInvalid) from None
        user = self.iserver.user_manager.get_user(self.iserver, username=username, password=password,
                                                  certificate=peer_certificate)
        if user is None:
            raise ServiceError(ua.StatusCodes.BadUserAccessDenied)
        return user  # type: ignore[no-any-return]

    async def close_session(self, delete_subs: bool = True) -> None:
        """Close, always with the session's subscriptions: nobody could take them over afterwards."""
        if self._expiry is not None:
            self._expiry.cancel()
        self.policy.sessions.pop(self.session_id, None)
        await super().close_session(True)
        if self.connection is not None:
            self.connection.forget(self)

    def may_outlive_connection(self) -> bool:
        """Part 4 6.7: an activated session with subscriptions waits for its client to come back on
        a new channel; only in secure mode, where a session can move (``channels``) at all."""
        return self.policy.secure and self.is_activated() and bool(self.own_subscriptions())

    # -- subscriptions, owned ----------------------------------------------------------------

    def own_subscriptions(self) -> list[Any]:
        return [s for s in self.subscription_service.subscriptions.values() if s.session_id == self.session_id]

    def _own(self, subscription_id: int) -> Any:
        sub = self.subscription_service.subscriptions.get(subscription_id)
        if sub is None or sub.session_id != self.session_id:
            raise ServiceError(ua.StatusCodes.BadSubscriptionIdInvalid)
        return sub

    def _owns(self, subscription_id: int) -> bool:
        sub = self.subscription_service.subscriptions.get(subscription_id)
        return sub is not None and sub.session_id == self.session_id

    def _check_subscription_quota(self) -> None:
        limits = self.policy.limits
        mine = len(self.own_subscriptions())
        users = sum(len(s.own_subscriptions()) for s in self.policy.sessions_of(self.user_key()))
        if mine >= limits.max_subscriptions_per_session or users >= limits.max_subscriptions_per_user:
            raise ServiceError(ua.StatusCodes.BadTooManySubscriptions)

    async def create_subscription(self, params: ua.CreateSubscriptionParameters, callback: Callable[..., Any],
                                  request_callback: Callable[..., Any] | None = None
                                  ) -> ua.CreateSubscriptionResult:
        self._check_subscription_quota()
        result = await super().create_subscription(params, callback, request_callback)
        serve_subscription(self.subscription_service.subscriptions[result.SubscriptionId])
        return result

    def modify_subscription(self, params: ua.ModifySubscriptionParameters) -> ua.ModifySubscriptionResult:
        self._own(params.SubscriptionId)
        return super().modify_subscription(params)

    async def delete_subscriptions(self, ids: list[int]) -> list[ua.StatusCode]:
        return await self._per_id(ids, super().delete_subscriptions)

    async def set_publishing_mode(self, params: ua.SetPublishingModeParameters) -> list[ua.StatusCode]:
        async def allowed(ids: list[int]) -> list[ua.StatusCode]:
            return await super(SkillSession, self).set_publishing_mode(
                ua.SetPublishingModeParameters(PublishingEnabled=params.PublishingEnabled, SubscriptionIds=ids))

        return await self._per_id(params.SubscriptionIds, allowed)

    async def _per_id(self, ids: Sequence[int], act: Callable[[list[int]], Awaitable[list[ua.StatusCode]]]
                      ) -> list[ua.StatusCode]:
        """``act`` on the caller's own ids; every other id is ``BadSubscriptionIdInvalid``."""
        self._check_operations(ids)
        mine = [self._owns(i) for i in ids]
        owned = [i for i, own in zip(ids, mine, strict=True) if own]
        done = iter(await act(owned) if owned else [])
        return [next(done) if own else ua.StatusCode(ua.StatusCodes.BadSubscriptionIdInvalid) for own in mine]

    def publish(self, acks: Any = None) -> tuple[int, list[ua.StatusCode]]:
        """Acknowledge the caller's own notifications only; no subscription: ``BadNoSubscription``."""
        mine = self.own_subscriptions()
        if not mine:
            raise ServiceError(ua.StatusCodes.BadNoSubscription)
        return len(mine), self.acknowledge(acks)

    def acknowledge(self, acks: Any) -> list[ua.StatusCode]:
        """Part 4 5.13.5: one result per acknowledgement, good only for the caller's own subscription."""
        self._check_operations(acks or [])
        results = []
        for ack in acks or []:
            if self._owns(ack.SubscriptionId):
                self.subscription_service.subscriptions[ack.SubscriptionId].publish([ack.SequenceNumber])
                results.append(ua.StatusCode())
            else:
                results.append(ua.StatusCode(ua.StatusCodes.BadSubscriptionIdInvalid))
        return results

    def _tell_transferred(self, sub: Any) -> None:
        """Part 4 5.13.7: the session a subscription left gets a StatusChangeNotification of
        ``Good_SubscriptionTransferred``, in answer to a Publish request it has queued or its next
        one (asyncua tells it nothing). One notice per subscription, at most as many as a user's
        subscriptions, so sessions passing subscriptions to and fro hold no more."""
        sid = int(sub.data.SubscriptionId)
        notice = ua.PublishResult(SubscriptionId=sid)
        notice.NotificationMessage.SequenceNumber = sub._notification_seq
        notice.NotificationMessage.NotificationData = [
            ua.StatusChangeNotification(Status=ua.StatusCode(ua.StatusCodes.GoodSubscriptionTransferred))]
        if self.connection is not None and self.connection.answer_queued_publish(self, notice):
            return
        self.transferred.pop(sid, None)
        self.transferred[sid] = notice
        while len(self.transferred) > self.policy.limits.max_subscriptions_per_user:
            self.transferred.pop(next(iter(self.transferred)))

    def next_transferred(self) -> ua.PublishResult | None:
        """The oldest notice of a subscription transferred away not yet sent, if any."""
        if not self.transferred:
            return None
        return self.transferred.pop(next(iter(self.transferred)))

    def republish(self, params: ua.RepublishParameters) -> ua.NotificationMessage:
        sub = self._own(params.SubscriptionId)
        retained = sub._not_acknowledged_results.get(params.RetransmitSequenceNumber)
        if retained is None:
            raise ServiceError(ua.StatusCodes.BadMessageNotAvailable)
        return retained.NotificationMessage

    async def transfer_subscriptions(  # type: ignore[override]
        self, params: ua.TransferSubscriptionsParameters, callback: Callable[..., Any],
        request_callback: Callable[..., Any] | None = None,
    ) -> list[ua.TransferResult]:
        """Part 4 5.13.7: only a named user's own subscriptions, from another of their sessions."""
        self._check_operations(params.SubscriptionIds)
        results = []
        for sub_id in params.SubscriptionIds:
            result = ua.TransferResult()
            sub = self.subscription_service.subscriptions.get(int(sub_id))
            owner = self.policy.sessions.get(sub.session_id) if sub is not None else None
            if sub is None or owner is None:
                result.StatusCode = ua.StatusCode(ua.StatusCodes.BadSubscriptionIdInvalid)
            elif not _same_named_user(owner.user, self.user):
                log.warning("refused to transfer subscription %s to session %s: another user's", sub_id, self.name)
                result.StatusCode = ua.StatusCode(ua.StatusCodes.BadUserAccessDenied)
            elif owner is not self and len(self.own_subscriptions()) >= self.policy.limits.max_subscriptions_per_session:
                result.StatusCode = ua.StatusCode(ua.StatusCodes.BadTooManySubscriptions)
            else:
                if owner.connection is not None:
                    owner.connection.drop_publish_callbacks(int(sub_id))
                sub.session_id = self.session_id
                sub.pub_result_callback = callback
                # asyncua's processor passes no request callback: the subscription kept taking the
                # Publish requests of the connection it left
                if request_callback is None and self.connection is not None:
                    request_callback = self.connection.get_publish_request
                    self.connection.wake_on_publish(int(sub_id))
                if request_callback is not None:
                    sub.pub_request_callback = request_callback
                result.AvailableSequenceNumbers = sorted(sub._not_acknowledged_results.keys())
                if owner is not self:
                    owner._tell_transferred(sub)
                    if owner.connection is not None and owner.connection is not self.connection:
                        owner.connection.answer_idle_publish_requests()
            results.append(result)
        return results

    # -- monitored items, owned and bounded ----------------------------------------------------

    def _users_event_items(self) -> int:
        """The event items of every session of this session's user (each costs the server work on
        every event it is offered)."""
        return sum(1 for session in {self, *self.policy.sessions_of(self.user_key())}
                   for sub in session.own_subscriptions()
                   for mdata in sub.monitored_item_srv._monitored_items.values()
                   if mdata.where_clause_evaluator is not None)

    def _watched(self) -> tuple[int, Counter[tuple[Any, int]]]:
        """How many items this session monitors, and how many per (node, attribute)."""
        per_node: Counter[tuple[Any, int]] = Counter()
        total = 0
        for sub in self.own_subscriptions():
            for mdata in sub.monitored_item_srv._monitored_items.values():
                total += 1
                rv = mdata.read_value_id
                if rv is not None:
                    per_node[(rv.NodeId, int(rv.AttributeId))] += 1
        return total, per_node

    async def create_monitored_items(self, params: ua.CreateMonitoredItemsParameters
                                     ) -> list[ua.MonitoredItemCreateResult]:
        self._own(params.SubscriptionId)
        self._check_operations(params.ItemsToCreate)
        limits = self.policy.limits
        total, per_node = self._watched()
        events = self._users_event_items()
        fits = []
        for item in params.ItemsToCreate:
            key = (item.ItemToMonitor.NodeId, int(item.ItemToMonitor.AttributeId))
            event = key[1] == ua.AttributeIds.EventNotifier
            fit = (total < limits.max_monitored_items_per_session and per_node[key] < limits.max_monitored_items_per_node
                   and not (event and events >= limits.max_event_items_per_user))
            if fit:
                total += 1
                per_node[key] += 1
                events += event
            fits.append(fit)
        accepted = [item for item, fit in zip(params.ItemsToCreate, fits, strict=True) if fit]
        if len(accepted) < len(fits):
            log.warning("session %s: %d monitored items refused (quota)", self.name, len(fits) - len(accepted))
        done = iter(await super().create_monitored_items(ua.CreateMonitoredItemsParameters(
            SubscriptionId=params.SubscriptionId, TimestampsToReturn=params.TimestampsToReturn,
            ItemsToCreate=accepted)) if accepted else [])
        return [next(done) if fit else ua.MonitoredItemCreateResult(
            StatusCode=ua.StatusCode(ua.StatusCodes.BadTooManyMonitoredItems)) for fit in fits]

    async def modify_monitored_items(self, params: ua.ModifyMonitoredItemsParameters
                                     ) -> list[ua.MonitoredItemModifyResult]:
        self._own(params.SubscriptionId)
        self._check_operations(params.ItemsToModify)
        for item in params.ItemsToModify:  # asyncua revises the queue size on create, not on modify
            item.RequestedParameters.QueueSize = min(item.RequestedParameters.QueueSize, self.policy.limits.max_queue_size)
        return await super().modify_monitored_items(params)

    async def delete_monitored_items(self, params: ua.DeleteMonitoredItemsParameters) -> list[ua.StatusCode]:
        self._own(params.SubscriptionId)
        self._check_operations(params.MonitoredItemIds)
        return await super().delete_monitored_items(params)

    async def set_monitoring_mode(self, params: ua.SetMonitoringModeParameters) -> list[ua.StatusCode]:
        self._own(params.SubscriptionId)
        self._check_operations(params.MonitoredItemIds)
        return await super().set_monitoring_mode(params)

    # -- bounded requests --------------------------------------------------------------------

    def _check_operations(self, operations: Sequence[Any], cap: int | None = None) -> None:
        if len(operations) > (cap or self.policy.limits.max_operations_per_request):
            raise ServiceError(ua.StatusCodes.BadTooManyOperations)

    async def _sliced(self, items: Sequence[T], handle: Callable[[list[T]], Awaitable[list[R]]],
                      cap: int | None = None) -> list[R]:
        """``handle`` the items one by one, letting other clients' requests run whenever this one has
        held the loop for ``slice_s`` (one Browse of a type node costs asyncua 15 ms)."""
        self._check_operations(items, cap)
        if len(items) == 1:
            return await handle(list(items))
        budget = self.policy.limits.slice_s
        results: list[R] = []
        since = time.perf_counter()
        for item in items:
            results.extend(await handle([item]))
            if time.perf_counter() - since >= budget:
                await asyncio.sleep(0)
                since = time.perf_counter()
        return results

    async def read(self, params: ua.ReadParameters) -> list[ua.DataValue]:
        async def part(nodes: list[ua.ReadValueId]) -> list[ua.DataValue]:
            return await super(SkillSession, self).read(ua.ReadParameters(
                MaxAge=params.MaxAge, TimestampsToReturn=params.TimestampsToReturn, NodesToRead=nodes))

        return await self._sliced(params.NodesToRead, part)

    async def write(self, params: ua.WriteParameters) -> list[ua.StatusCode]:
        async def part(nodes: list[ua.WriteValue]) -> list[ua.StatusCode]:
            return await super(SkillSession, self).write(ua.WriteParameters(NodesToWrite=nodes))

        return await self._sliced(params.NodesToWrite, part)

    async def browse(self, params: ua.BrowseParameters) -> list[ua.BrowseResult]:
        async def part(nodes: list[ua.BrowseDescription]) -> list[ua.BrowseResult]:
            return await super(SkillSession, self).browse(ua.BrowseParameters(
                View=params.View, RequestedMaxReferencesPerNode=params.RequestedMaxReferencesPerNode,
                NodesToBrowse=nodes))

        return await self._sliced(params.NodesToBrowse, part, self.policy.limits.max_nodes_per_browse)

    async def translate_browsepaths_to_nodeids(self, params: list[ua.BrowsePath]) -> list[ua.BrowsePathResult]:
        return await self._sliced(params, super().translate_browsepaths_to_nodeids)

    async def history_read(self, params: ua.HistoryReadParameters) -> list[ua.HistoryReadResult]:
        """Event history: at most ``MAX_NODES_PER_HISTORY_READ_EVENTS`` nodes (each may scan every
        journal of the server) and a filter ``eventfilter`` takes (``BadEventFilterInvalid``)."""
        details = params.HistoryReadDetails
        events = isinstance(details, ua.ReadEventDetails)
        self._check_operations(params.NodesToRead, MAX_NODES_PER_HISTORY_READ_EVENTS if events else None)
        if events and (fault := filter_fault(details.Filter)) is not None:
            log.warning("session %s: HistoryRead of events refused: %s", self.name, fault)
            raise ServiceError(ua.StatusCodes.BadEventFilterInvalid)
        return await super().history_read(params)

    async def call(self, params: list[ua.CallMethodRequest]) -> list[ua.CallMethodResult]:
        """Each method checked against the caller's role before it runs (``security.server.Authorizer``);
        ConditionRefresh only into the caller's own subscription (asyncua takes any id)."""
        self._check_operations(params)
        foreign = [r.MethodId in _REFRESH and not self._refreshes_own(r) for r in params]
        allowed = [r for r, bad in zip(params, foreign, strict=True) if not bad]
        done = iter(await self.policy.authorizer.call(self, allowed, super().call) if allowed else [])
        return [ua.CallMethodResult(StatusCode=ua.StatusCode(ua.StatusCodes.BadSubscriptionIdInvalid)) if bad
                else next(done) for bad in foreign]

    def _refreshes_own(self, request: ua.CallMethodRequest) -> bool:
        args = request.InputArguments or []
        return bool(args) and isinstance(args[0].Value, int) and self._owns(args[0].Value)

    # -- no model editing from the wire ------------------------------------------------------

    async def add_nodes(self, params: list[ua.AddNodesItem]) -> list[ua.AddNodesResult]:
        raise ServiceError(ua.StatusCodes.BadServiceUnsupported)

    async def delete_nodes(self, params: ua.DeleteNodesParameters) -> list[ua.StatusCode]:
        raise ServiceError(ua.StatusCodes.BadServiceUnsupported)

    async def add_references(self, params: list[ua.AddReferencesItem]) -> list[ua.StatusCode]:
        raise ServiceError(ua.StatusCodes.BadServiceUnsupported)

    async def delete_references(self, params: list[ua.DeleteReferencesItem]) -> list[ua.StatusCode]:
        raise ServiceError(ua.StatusCodes.BadServiceUnsupported)


def _same_named_user(a: User | None, b: User | None) -> bool:
    name = getattr(a, "name", None)
    return name is not None and name == getattr(b, "name", None)
