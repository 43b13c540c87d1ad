"""Typed blackboard, port declarations and ``{key}`` remapping (BehaviorTree.CPP style).

A node type declares its ports::

    class MoveAbsolute(Action):
        ports = (InputPort("Target", float), OutputPort("Reached", float))

and an instance maps each port either to a blackboard entry (``remap={"Target": "{goal}"}``,
``"{=}"`` meaning the entry named like the port) or to a literal (``remap={"Target": "0.5"}``;
strings are converted to the port's type when the tree is built). Entries are typed: the first
port (or :meth:`Blackboard.declare`) that uses a key fixes its type, and a port of another type
on the same key is rejected when the tree is built (:meth:`Node.setup`), not at tick time.

A :class:`Blackboard` may be scoped (a SubTree's): ``remap`` routes some of its keys to the
parent's entries (or to literals) and ``autoremap`` routes every other unknown key to the parent.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

from .errors import BlackboardError

__all__ = [
    "MISSING",
    "Blackboard",
    "InOutPort",
    "InputPort",
    "OutputPort",
    "Port",
    "convert",
    "is_key_reference",
    "type_name",
    "types_compatible",
]


class _Missing:
    __slots__ = ()

    def __repr__(self) -> str:
        return "MISSING"

    def __bool__(self) -> bool:
        return False


MISSING: Any = _Missing()

Listener = Callable[[str, Any], None]


def type_name(t: type) -> str:
    return "any" if t is object else getattr(t, "__name__", str(t))


def types_compatible(port_type: type, entry_type: type) -> bool:
    """Same type, ``object`` (any) on either side, a subclass, or an int entry read as a float."""
    if port_type is entry_type or port_type is object or entry_type is object:
        return True
    if port_type is float and entry_type is int:
        return True
    try:
        return issubclass(entry_type, port_type) and not (entry_type is bool and port_type is not bool)
    except TypeError:
        return False


def _value_ok(t: type, value: Any) -> bool:
    if t is object or value is None:
        return True
    if t is float:
        return isinstance(value, int | float) and not isinstance(value, bool)
    if t is int:
        return isinstance(value, int) and not isinstance(value, bool)
    try:
        return isinstance(value, t)
    except TypeError:
        return True


_TRUE = {"true", "1", "yes", "on"}
_FALSE = {"false", "0", "no", "off"}


def convert(t: type, value: Any) -> Any:
    """Convert a literal (typically a string from XML) to ``t``; ValueError if it cannot be.

    None is "not set" for a port of any type (an optional port's default) and passes unchanged."""
    if not isinstance(value, str) or t is str or t is object:
        if not _value_ok(t, value):
            raise ValueError(f"{value!r} is not a {type_name(t)}")
        return float(value) if t is float and value is not None else value
    text = value.strip()
    if t is bool:
        low = text.lower()
        if low in _TRUE:
            return True
        if low in _FALSE:
            return False
        raise ValueError(f"{value!r} is not a bool")
    if t is int:
        return int(text, 0)
    if t is float:
        return float(text)
    from_string = getattr(t, "from_string", None)
    if callable(from_string):
        return from_string(text)
    try:
        return t(text)
    except Exception as exc:  # noqa: BLE001 - any conversion failure is a ValueError here
        raise ValueError(f"{value!r} is not a {type_name(t)}: {exc}") from None


def is_key_reference(value: Any) -> bool:
    """True for ``"{key}"`` (a blackboard entry), as opposed to a literal."""
    return isinstance(value, str) and len(value) >= 3 and value[0] == "{" and value[-1] == "}"


@dataclass(frozen=True)
class Port:
    """A declared port of a node type. ``default`` MISSING means required (inputs)."""

    name: str
    type: type = object
    default: Any = MISSING
    description: str = ""
    direction: str = field(default="input")

    @property
    def required(self) -> bool:
        return self.direction != "output" and self.default is MISSING



def InputPort(name: str, type: type = object, default: Any = MISSING, description: str = "") -> Port:  # noqa: N802, A002
    """An input port: read with ``node.get_input(name)``."""
    return Port(name, type, default, description, "input")


def OutputPort(name: str, type: type = object, description: str = "") -> Port:  # noqa: N802, A002
    """An output port: written with ``node.set_output(name, value)``; must map to ``{key}``."""
    return Port(name, type, MISSING, description, "output")


def InOutPort(name: str, type: type = object, default: Any = MISSING, description: str = "") -> Port:  # noqa: N802, A002
    """A port read and written by the node."""
    return Port(name, type, default, description, "inout")


class Blackboard:
    """Typed key/value store shared by the nodes of a tree (a Mapping for condition expressions).

    ``set`` checks the value against the entry's type and notifies listeners (the Runner wakes on
    every change). ``bb[key]`` raises KeyError for an entry that holds no value yet.
    """

    __slots__ = ("name", "parent", "_values", "_types", "_origins", "_remap", "_autoremap", "_listeners", "_seq")

    def __init__(
        self,
        initial: Mapping[str, Any] | None = None,
        *,
        parent: Blackboard | None = None,
        remap: Mapping[str, Any] | None = None,
        autoremap: bool = False,
        name: str = "",
    ) -> None:
        self.name = name
        self.parent = parent
        self._values: dict[str, Any] = {}
        self._types: dict[str, type] = {}
        self._origins: dict[str, str] = {}
        self._remap: dict[str, tuple[str, Any]] = {}
        self._autoremap = autoremap
        self._listeners: list[Listener] = []
        self._seq: dict[str, int] = {}
        for key, target in (remap or {}).items():
            if is_key_reference(target):
                if parent is None:
                    raise BlackboardError(f"remapping {key} -> {target} needs a parent blackboard")
                pkey = target[1:-1]
                self._remap[key] = ("key", key if pkey == "=" else pkey)
            else:
                self._remap[key] = ("literal", target)
        for key, value in (initial or {}).items():
            self.set(key, value)

    # -- routing ---------------------------------------------------------------------------
    def _route(self, key: str) -> tuple[Blackboard, str] | None:
        """(blackboard, key) that really holds ``key``; None for a literal remap."""
        bb: Blackboard = self
        while True:
            r = bb._remap.get(key)
            if r is not None:
                if r[0] == "literal":
                    return None
                assert bb.parent is not None
                bb, key = bb.parent, r[1]
                continue
            if key in bb._types or key in bb._values or not bb._autoremap or bb.parent is None:
                return bb, key
            bb = bb.parent

    # -- declarations ----------------------------------------------------------------------
    def declare(self, key: str, type: type = object, default: Any = MISSING, origin: str = "") -> None:  # noqa: A002
        """Fix the type of ``key`` (BlackboardError if it already has an incompatible one)."""
        route = self._route(key)
        if route is None:
            value = self._literal(key)
            if not _value_ok(type, value):
                raise BlackboardError(f"{key!r} is remapped to {value!r}, which is not a {type_name(type)}")
            return
        bb, k = route
        old = bb._types.get(k)
        if old is None or old is object:
            if k in bb._values and not _value_ok(type, bb._values[k]):
                raise BlackboardError(
                    f"blackboard entry {k!r} holds {bb._values[k]!r}, not a {type_name(type)}"
                    + (f" (required by {origin})" if origin else "")
                )
            if type is not object or old is None:
                bb._types[k] = type
                bb._origins[k] = origin
        elif not (types_compatible(type, old) or types_compatible(old, type)):
            first = bb._origins.get(k) or "an earlier declaration"
            raise BlackboardError(
                f"type mismatch on blackboard entry {k!r}: {origin or 'a declaration'} uses "
                f"{type_name(type)}, but it was declared {type_name(old)} by {first}"
            )
        if default is not MISSING and k not in bb._values:
            bb._values[k] = default

    def entry_type(self, key: str) -> type | None:
        route = self._route(key)
        if route is None:
            return object
        bb, k = route
        return bb._types.get(k)

    def _literal(self, key: str) -> Any:
        bb: Blackboard = self
        while True:
            kind, target = bb._remap[key]
            if kind == "literal":
                return target
            assert bb.parent is not None
            bb, key = bb.parent, target

    # -- values ----------------------------------------------------------------------------
    def set(self, key: str, value: Any) -> None:
        """Write ``value``; BlackboardError if the entry's type does not accept it."""
        route = self._route(key)
        if route is None:
            raise BlackboardError(f"{key!r} is remapped to a literal and cannot be written")
        bb, k = route
        t = bb._types.get(k)
        if t is not None and not _value_ok(t, value):
            raise BlackboardError(
                f"blackboard entry {k!r} is {type_name(t)}; cannot store {value!r} ({type(value).__name__})"
            )
        if t is float and isinstance(value, int):
            value = float(value)
        bb._values[k] = value
        bb._seq[k] = bb._seq.get(k, 0) + 1
        bb._notify(k, value)

    def _notify(self, key: str, value: Any) -> None:
        bb: Blackboard | None = self
        while bb is not None:
            for fn in bb._listeners:
                fn(key, value)
            bb = bb.parent

    def get(self, key: str, default: Any = None) -> Any:
        try:
            return self[key]
        except KeyError:
            return default

    def __getitem__(self, key: str) -> Any:
        try:
            return self._values[key]
        except KeyError:
            pass
        route = self._route(key)
        if route is None:
            return self._literal(key)
        bb, k = route
        return bb._values[k]

    def __contains__(self, key: object) -> bool:
        if not isinstance(key, str):
            return False
        try:
            self[key]
        except KeyError:
            return False
        return True

    def sequence_id(self, key: str) -> int | None:
        """How many times ``key`` was written (0: declared, never written); None: no such entry.
        WasEntryUpdated and SkipUnlessUpdated compare it with the count they saw last."""
        route = self._route(key)
        if route is None:
            return 0
        bb, k = route
        if k in bb._seq:
            return bb._seq[k]
        return 0 if k in bb._types or k in bb._values else None

    def unset(self, key: str) -> None:
        route = self._route(key)
        if route is not None:
            route[0]._values.pop(route[1], None)

    def keys(self) -> list[str]:
        """The keys that hold a value here (not the parent's)."""
        return list(self._values)

    def items(self) -> list[tuple[str, Any]]:
        return list(self._values.items())

    def __iter__(self) -> Iterator[str]:
        return iter(list(self._values))

    def __len__(self) -> int:
        return len(self._values)

    def types(self) -> dict[str, type]:
        return dict(self._types)

    def subscribe(self, fn: Listener) -> Callable[[], None]:
        """Call ``fn(key, value)`` on every write here or in a child scope; returns an unsubscriber."""
        self._listeners.append(fn)

        def unsubscribe() -> None:
            if fn in self._listeners:
                self._listeners.remove(fn)

        return unsubscribe

    def scope(
        self, remap: Mapping[str, Any] | None = None, autoremap: bool = False, name: str = ""
    ) -> Blackboard:
        """A child blackboard (a SubTree's) with the given remapping onto this one."""
        return Blackboard(parent=self, remap=remap, autoremap=autoremap, name=name)

    def __repr__(self) -> str:
        return f"Blackboard({self._values!r})"
