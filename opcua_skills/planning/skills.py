"""What the planner knows about skills: :class:`SkillDescription`, the :class:`SkillLibrary` and
the :class:`BTFactory` protocol through which the orchestrator supplies the leaves.

The planner never talks to devices. The orchestrator adapts each discovered skill to a
``SkillDescription`` (its pre/inv/post *predicates*, priority, cost, data flow), registers it in
a ``SkillLibrary`` (adding and removing skills as devices appear and disappear; every change
bumps ``version``), and implements ``BTFactory`` to turn a description into an executable leaf
(a RemoteSkill) and a predicate into a condition leaf (a RemoteCondition).

Ordering of achievers (docs/architecture.md: "by priority, then cost, then name"): a **larger
priority comes first**, then a **lower cost**, then the key in ascending order.

Data flow: ``provides`` maps a result name to a blackboard key (``{"Position": "{axis_target}"}``),
``consumes`` maps a parameter name to a blackboard key (``{"Target": "{axis_target}"}``). The
factory gives the skill leaf these as port remappings (``remap = {**consumes, **provides}``), so
a looked-up HMI skill's result reaches the axis skill's parameter through the blackboard.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Protocol, runtime_checkable

from opcua_skills.bt import Node

__all__ = ["BTFactory", "LibrarySnapshot", "SkillDescription", "SkillLibrary", "order_key"]


def _key_ref(value: str) -> str:
    """``"axis_target"`` or ``"{axis_target}"`` -> ``"{axis_target}"`` (a blackboard reference)."""
    v = value.strip()
    if len(v) >= 3 and v[0] == "{" and v[-1] == "}":
        return v
    if not v:
        raise ValueError("a blackboard key must not be empty")
    return "{" + v + "}"


def _predicates(value: Iterable[str] | str, what: str) -> tuple[str, ...]:
    if isinstance(value, str):
        value = (value,)
    out = tuple(value)
    for p in out:
        if not isinstance(p, str) or not p:
            raise ValueError(f"{what}: a predicate must be a non-empty string, not {p!r}")
    return out


@dataclass(frozen=True)
class SkillDescription:
    """A skill as the planner sees it (immutable; equal descriptions compare equal).

    ``key`` is unique in a library (``"Axis.MoveAbsolute"``; default ``"<device>.<name>"``).
    ``pre``/``inv``/``post`` are predicate strings (``"axis.target_set"``); lists are accepted
    and stored as tuples. ``provides``/``consumes`` values are normalised to ``"{key}"``.
    ``clobbers`` optionally names predicates the skill may make false (informational: shown
    by ``plan()``; the run-time conflict handling does not need it).
    """

    device: str
    name: str
    pre: tuple[str, ...] = ()
    inv: tuple[str, ...] = ()
    post: tuple[str, ...] = ()
    priority: int = 0
    cost: float = 1.0
    provides: Mapping[str, str] = field(default_factory=dict, hash=False)
    consumes: Mapping[str, str] = field(default_factory=dict, hash=False)
    clobbers: tuple[str, ...] = ()
    key: str = ""

    def __post_init__(self) -> None:
        if not self.device or not self.name:
            raise ValueError("a SkillDescription needs a device and a name")
        object.__setattr__(self, "key", self.key or f"{self.device}.{self.name}")
        for what in ("pre", "inv", "post", "clobbers"):
            object.__setattr__(self, what, _predicates(getattr(self, what), f"{self.key}.{what}"))
        if not self.post:
            raise ValueError(f"{self.key}: a skill needs at least one postcondition to be planned with")
        if self.cost < 0:
            raise ValueError(f"{self.key}: cost must not be negative")
        for what in ("provides", "consumes"):
            m = {str(k): _key_ref(v) for k, v in dict(getattr(self, what)).items()}
            object.__setattr__(self, what, MappingProxyType(m))

    @property
    def remap(self) -> dict[str, str]:
        """Port remapping for the skill leaf: consumed parameters and provided results."""
        return {**self.consumes, **self.provides}

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SkillDescription):
            return NotImplemented
        return self._identity() == other._identity()

    def __hash__(self) -> int:
        return hash((self.key, self.pre, self.inv, self.post, self.priority, self.cost))

    def _identity(self) -> tuple[Any, ...]:
        return (
            self.key,
            self.device,
            self.name,
            self.pre,
            self.inv,
            self.post,
            self.priority,
            self.cost,
            tuple(sorted(self.provides.items())),
            tuple(sorted(self.consumes.items())),
            self.clobbers,
        )


def order_key(desc: SkillDescription) -> tuple[int, float, str]:
    """Sort key of achievers: larger priority first, then lower cost, then key."""
    return (-desc.priority, desc.cost, desc.key)


@dataclass(frozen=True)
class LibrarySnapshot:
    """An immutable view of a library at one version (what a plan was made from)."""

    version: int
    skills: Mapping[str, SkillDescription]
    _index: Mapping[str, tuple[SkillDescription, ...]] = field(repr=False, compare=False)

    def achievers(self, predicate: str) -> tuple[SkillDescription, ...]:
        """Skills whose postcondition contains ``predicate``, in planning order."""
        return self._index.get(predicate, ())

    def __contains__(self, key: object) -> bool:
        return key in self.skills

    def __len__(self) -> int:
        return len(self.skills)


Listener = Callable[["SkillLibrary"], None]


class SkillLibrary:
    """A mutable registry of skill descriptions with a version counter.

    ``add``/``remove``/``remove_device``/``clear`` bump ``version`` (a no-op change does not) and
    notify subscribers; ``achievers(predicate)`` is indexed and cached per version.
    """

    def __init__(self, skills: Iterable[SkillDescription] = ()) -> None:
        self._skills: dict[str, SkillDescription] = {}
        self.version = 0
        self._index: dict[str, tuple[SkillDescription, ...]] | None = None
        self._listeners: list[Listener] = []
        for s in skills:
            self._skills[s.key] = s
        if self._skills:
            self.version = 1

    # -- changes ---------------------------------------------------------------------------
    def add(self, desc: SkillDescription, replace: bool = False) -> None:
        """Register ``desc``; a key already present raises ValueError unless ``replace``."""
        old = self._skills.get(desc.key)
        if old is not None and not replace:
            raise ValueError(f"skill {desc.key} is already in the library")
        if old == desc:
            return
        self._skills[desc.key] = desc
        self._changed()

    def update(self, skills: Iterable[SkillDescription]) -> None:
        """Add or replace several skills as one change (one version step)."""
        changed = False
        for s in skills:
            if self._skills.get(s.key) != s:
                self._skills[s.key] = s
                changed = True
        if changed:
            self._changed()

    def remove(self, key: str) -> SkillDescription:
        """Remove and return the skill ``key`` (KeyError if absent)."""
        try:
            desc = self._skills.pop(key)
        except KeyError:
            raise KeyError(f"no skill {key} in the library") from None
        self._changed()
        return desc

    def discard(self, key: str) -> bool:
        """Remove ``key`` if present; True if something was removed."""
        if key not in self._skills:
            return False
        self.remove(key)
        return True

    def remove_device(self, device: str) -> list[SkillDescription]:
        """Remove every skill of ``device`` (a device disappeared) as one change."""
        gone = [s for s in self._skills.values() if s.device == device]
        for s in gone:
            del self._skills[s.key]
        if gone:
            self._changed()
        return gone

    def clear(self) -> None:
        if self._skills:
            self._skills.clear()
            self._changed()

    def _changed(self) -> None:
        self.version += 1
        self._index = None
        for fn in list(self._listeners):
            fn(self)

    def subscribe(self, fn: Listener) -> Callable[[], None]:
        """Call ``fn(library)`` after every change; returns an unsubscriber."""
        self._listeners.append(fn)

        def unsubscribe() -> None:
            if fn in self._listeners:
                self._listeners.remove(fn)

        return unsubscribe

    # -- queries ---------------------------------------------------------------------------
    def _build_index(self) -> dict[str, tuple[SkillDescription, ...]]:
        by_pred: dict[str, list[SkillDescription]] = {}
        for s in self._skills.values():
            for p in dict.fromkeys(s.post):
                by_pred.setdefault(p, []).append(s)
        index = {p: tuple(sorted(v, key=order_key)) for p, v in by_pred.items()}
        self._index = index
        return index

    def achievers(self, predicate: str) -> tuple[SkillDescription, ...]:
        """Skills whose postcondition contains ``predicate``: larger priority first, then lower
        cost, then key. Empty when none."""
        index = self._index if self._index is not None else self._build_index()
        return index.get(predicate, ())

    def snapshot(self) -> LibrarySnapshot:
        """An immutable copy at the current version."""
        index = self._index if self._index is not None else self._build_index()
        return LibrarySnapshot(self.version, MappingProxyType(dict(self._skills)), MappingProxyType(index))

    def get(self, key: str) -> SkillDescription | None:
        return self._skills.get(key)

    def __getitem__(self, key: str) -> SkillDescription:
        return self._skills[key]

    def __contains__(self, key: object) -> bool:
        return key in self._skills

    def __iter__(self) -> Iterator[SkillDescription]:
        return iter(list(self._skills.values()))

    def __len__(self) -> int:
        return len(self._skills)

    def __repr__(self) -> str:
        return f"<SkillLibrary {len(self._skills)} skills, version {self.version}>"


@runtime_checkable
class BTFactory(Protocol):
    """What the orchestrator implements so that the planner can build executable trees.

    Both methods return a *fresh* node on every call (a node has one parent).

    - ``skill_leaf(desc)``: F_skill of the description, e.g. a RemoteSkill; its ports are
      remapped with ``desc.remap`` (consumed parameters read, provided results written).
    - ``condition(predicate)``: a condition leaf that evaluates the predicate (SUCCESS when it
      holds, FAILURE otherwise, never RUNNING), e.g. a RemoteCondition.
    """

    def skill_leaf(self, desc: SkillDescription) -> Node: ...

    def condition(self, predicate: str) -> Node: ...
