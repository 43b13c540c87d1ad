"""How our servers publish a subscription: through a burst of changes, and without deep copies.

Two costs of asyncua 2.1.0 (``internal_subscription.py``, ``monitored_item_service.py``) that a
server of 100 devices meets when 1000 skills start at once:

- a subscription of PublishingInterval 0 is published at every queued change (asyncua has no
  timer for it) and, when no Publish request of the client is waiting, that counts as one missed
  publishing cycle; past ``RevisedLifetimeCount`` of them asyncua declares the subscription
  expired, deletes its monitored items and then recurses without end re-announcing BadTimeout
  (``publish_results`` -> ``trigger_statuschange`` -> ``publish_results``). A client keeps one
  Publish request outstanding, so more changed items than the lifetime count between two of its
  requests killed a live client's subscription. Here a missed publish of an interval-0
  subscription is no cycle: its changes stay queued and go out with the next Publish request, as
  before. Such a subscription has no time base for a lifetime; it ends with its session, which
  ends with its connection or its session timeout (``sessions.py``, ``channels.py``).
  Subscriptions with an interval keep asyncua's lifetime.
- every data change is ``copy.deepcopy``'d into each monitored item watching it (to compare the
  next one with): about 50 us per change, more than everything else a change costs. A value that
  cannot change in place - a scalar number, string, bytes, time, or a NodeId, LocalizedText or
  QualifiedName, which nobody mutates - is kept as the very DataValue the address space keeps;
  anything else (arrays, structures) is still deep-copied.
"""

from __future__ import annotations

import copy
from datetime import datetime
from typing import Any

from asyncua import ua
from asyncua.server.monitored_item_service import MonitoredItemValues

__all__ = ["events_watched", "serve_subscription"]

_SHAREABLE = (bool, int, float, str, bytes, datetime, type(None), ua.NodeId, ua.LocalizedText, ua.QualifiedName)


def events_watched(subscription_service: Any) -> bool:
    """Whether any subscription of the server (a client's or the server's own) monitors events.

    An event nobody monitors reaches no one, so a caller may skip building it; asyncua 2.1.0 keeps
    each subscription's event items in ``monitored_item_srv._monitored_events``."""
    return any(sub.monitored_item_srv._monitored_events for sub in subscription_service.subscriptions.values())


def serve_subscription(subscription: Any) -> None:
    """Install both rules of the module docstring on one new ``InternalSubscription``."""
    publish_results = subscription.publish_results

    async def publish(requestdata: Any = None) -> bool:
        cycles = subscription._publish_cycles_count
        published: bool = await publish_results(requestdata)
        if not published and subscription.data.RevisedPublishingInterval <= 0:
            subscription._publish_cycles_count = cycles  # no interval, no cycle missed
        return published

    subscription.publish_results = publish
    items = subscription.monitored_item_srv
    make = items._make_monitored_item_common

    def make_item(params: ua.MonitoredItemCreateRequest) -> tuple[ua.MonitoredItemCreateResult, Any]:
        result, mdata = make(params)
        mdata.mvalue = _KeptValues()
        return result, mdata

    items._make_monitored_item_common = make_item


class _KeptValues(MonitoredItemValues):
    """A monitored item's current and previous value, shared with the address space when immutable."""

    def set_current_datavalue(self, cur_val: ua.DataValue) -> None:
        variant = cur_val.Value
        self.old_dvalue = self.get_current_datavalue()
        if variant is not None and not variant.is_array and isinstance(variant.Value, _SHAREABLE):
            self.current_dvalue = cur_val
        else:
            self.current_dvalue = copy.deepcopy(cur_val)
