"""BehaviorTree.CPP's script language, parsed once into closures over the typed blackboard.

Used by ``Script``, ``ScriptCondition``, ``Precondition`` and the pre/post-condition attributes
(``_skipIf="!ready"``, ``_onSuccess="count += 1"``). A script is statements separated by ``;``;
its value is the last one's::

    A := 5; msg := 'hello'; A > 3 && msg != 'bye' ? 'go' : 'stop'

- literals: integers (``42``, ``0x2A``), reals (``3.14``, ``1e-3``), ``'strings'``, ``true``/``false``;
  names are blackboard entries (``@name``: the root blackboard's), or enum names registered with
  the tree's registry (enums take precedence);
- ``:=`` creates an entry (its type is fixed by the first value: number, string or bool), ``=``
  assigns an existing one (converting a string to the entry's type), ``+= -= *= /=``;
- ``+ - * /`` (``/`` is real division), ``..`` concatenates strings (and numbers), ``+`` also joins
  two strings; ``& | ^ ~`` on integers; ``== != < <= > >=`` (chainable: ``1 < x < 3``; a string
  compared with a number is read as a number, or as an enum name); ``&& || !``; ``c ? a : b``.

Precedence, lowest first: assignment, ``?:``, ``||``, ``&&``, ``|``, ``^``, ``&``, comparisons,
``+ - ..``, ``* /``, unary ``- ! ~``. A syntax error raises :class:`ScriptError` with the column;
evaluation errors (a missing entry, mixing types) raise ScriptError when the script runs.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from typing import Any, Protocol, cast

from .blackboard import Blackboard, convert
from .errors import BlackboardError, ScriptError

__all__ = ["Script", "ScriptPort", "compile_script", "truthy"]

Eval = Callable[[Blackboard], Any]

_EPS = 1.1920928955078125e-07  # float epsilon: BehaviorTree.CPP's tolerance for == on reals

_TOKEN = re.compile(
    r"""(?P<ws>\s+)
      | (?P<hex>0[xX][0-9A-Fa-f]+)
      | (?P<num>\d+(?:\.\d+)?(?:[eE][+-]?\d+)?)
      | (?P<str>'[^']*'|"[^"]*")
      | (?P<name>@?[A-Za-z_][A-Za-z0-9_]*)
      | (?P<op>:=|\+=|-=|\*=|/=|==|!=|<=|>=|&&|\|\||\.\.|[-+*/<>!~&|^?:()=;])""",
    re.VERBOSE,
)
_ASSIGN = {":=", "=", "+=", "-=", "*=", "/="}
_BINARY = {"||": 1, "&&": 2, "|": 3, "^": 4, "&": 5, "==": 6, "!=": 6, "<": 6, "<=": 6, ">": 6, ">=": 6,
           "+": 7, "-": 7, "..": 7, "*": 8, "/": 8}
_COMPARISON = 6


class Script(Protocol):
    """A compiled script: ``script(blackboard)`` runs it and returns the last statement's value;
    ``source`` is its text."""

    source: str

    def __call__(self, bb: Blackboard) -> Any: ...


def truthy(v: Any) -> bool:
    """A script value as a condition: a number is true when not 0; a string only as 'true'/'false'."""
    if isinstance(v, bool):
        return v
    if isinstance(v, int | float):
        return v != 0
    if isinstance(v, str):
        low = v.strip().lower()
        if low in ("true", "1"):
            return True
        if low in ("false", "0"):
            return False
        raise ScriptError(f"the string {v!r} is not a boolean")
    raise ScriptError(f"{v!r} is not a boolean")


class ScriptPort:
    """A script read from a node's input port ``port``: compiled once when the port holds a
    literal (so errors show when the tree is built), recompiled only when a script text read
    from the blackboard changes."""

    __slots__ = ("port", "enums", "script", "literal")

    def __init__(self, node: Any, port: str, enums: Mapping[str, int] | None) -> None:
        self.port = port
        self.enums = dict(enums or {})
        raw = node.remap.get(port)
        self.script: Script | None = None
        self.literal = isinstance(raw, str) and not (raw.startswith("{") and raw.endswith("}"))
        if self.literal:
            self.script = compile_script(raw, self.enums)

    def get(self, node: Any) -> Script:
        if self.literal:
            assert self.script is not None
            return self.script
        text = str(node.get_input(self.port))
        sc = self.script
        if sc is None or sc.source != text:
            sc = self.script = compile_script(text, self.enums)
        return sc


def compile_script(source: str, enums: Mapping[str, int] | None = None) -> Script:
    """Parse ``source`` once; ScriptError (with the 1-based column) if it is not a valid script."""
    parser = _Parser(source, dict(enums or {}))
    run = parser.script()

    def script(bb: Blackboard) -> Any:
        return run(bb)

    compiled = run if getattr(run, "source", None) is None and not hasattr(run, "const") else script
    compiled.source = source  # type: ignore[attr-defined]
    return cast(Script, compiled)


# -- tokens -----------------------------------------------------------------------------------
def _tokenize(src: str) -> list[tuple[str, str, int]]:
    out: list[tuple[str, str, int]] = []
    pos = 0
    n = len(src)
    while pos < n:
        m = _TOKEN.match(src, pos)
        if m is None:
            what = "an unterminated string" if src[pos] in "'\"" else f"unexpected character {src[pos]!r}"
            raise ScriptError(what, pos + 1, src)
        kind = m.lastgroup
        assert kind is not None
        text = m.group()
        end = m.end()
        if kind in ("hex", "num") and end < n and (src[end].isalnum() or src[end] in "_" or
                                                   (src[end] == "." and src[end:end + 2] != "..")):
            raise ScriptError(f"malformed number {src[pos:end + 1]!r}", pos + 1, src)
        if kind != "ws":
            out.append((kind, text, pos + 1))
        pos = end
    out.append(("end", "", n + 1))
    return out


# -- values -----------------------------------------------------------------------------------
def _is_number(v: Any) -> bool:
    return isinstance(v, int | float)


def _text(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float) and v.is_integer() and abs(v) < 1e16:
        return str(int(v))
    return str(v)


def _as_int(v: Any, op: str) -> int:
    if isinstance(v, bool):
        return int(v)
    if isinstance(v, int):
        return v
    if isinstance(v, float) and v.is_integer():
        return int(v)
    raise ScriptError(f"operator {op} needs integers, not {_text(v)!r}")


def _string_number(v: str, enums: Mapping[str, int]) -> float:
    if v == "true":
        return 1.0
    if v == "false":
        return 0.0
    if v in enums:
        return float(enums[v])
    try:
        return float(v)
    except ValueError:
        raise ScriptError(f"cannot compare the string {v!r} with a number") from None


def _root(bb: Blackboard) -> Blackboard:
    while bb.parent is not None:
        bb = bb.parent
    return bb


def _arith(op: str) -> Callable[[Any, Any], Any]:
    def apply(a: Any, b: Any) -> Any:
        if _is_number(a) and _is_number(b):
            if op == "+":
                return a + b
            if op == "-":
                return a - b
            if op == "*":
                return a * b
            if op == "/":
                if b == 0:
                    raise ScriptError("division by zero")
                return a / b
            if op == "..":
                return _text(a) + _text(b)
            ai, bi = _as_int(a, op), _as_int(b, op)
            return ai & bi if op == "&" else ai | bi if op == "|" else ai ^ bi
        if isinstance(a, str) and isinstance(b, str) and op in ("+", ".."):
            return a + b
        if op == ".." and (isinstance(a, str) or isinstance(b, str)):
            return _text(a) + _text(b)
        raise ScriptError(f"operator {op} is not defined for {_text(a)!r} and {_text(b)!r}")

    return apply


_ORDER: dict[str, Callable[[Any, Any], bool]] = {
    "<": lambda x, y: x < y, "<=": lambda x, y: x <= y, ">": lambda x, y: x > y, ">=": lambda x, y: x >= y,
}


def _compare(op: str, a: Any, b: Any, enums: Mapping[str, int]) -> bool:
    ta, tb = type(a), type(b)
    if (ta is int or ta is float) and (tb is int or tb is float):
        if op == "==":
            return a == b if ta is int and tb is int else abs(a - b) <= _EPS
        if op == "!=":
            return a != b if ta is int and tb is int else abs(a - b) > _EPS
        return bool(_ORDER[op](a, b))
    if isinstance(a, str) and isinstance(b, str):
        x: Any = a
        y: Any = b
    elif _is_number(a) and _is_number(b):
        x, y = a, b
    elif isinstance(a, str) and _is_number(b):
        x, y = _string_number(a, enums), b
    elif _is_number(a) and isinstance(b, str):
        x, y = a, _string_number(b, enums)
    else:
        raise ScriptError(f"cannot compare {a!r} and {b!r}")
    if op in ("==", "!="):
        if isinstance(x, float) or isinstance(y, float):
            same = abs(x - y) <= _EPS
        else:
            same = x == y
        return same if op == "==" else not same
    if op == "<":
        return bool(x < y)
    if op == "<=":
        return bool(x <= y)
    if op == ">":
        return bool(x > y)
    return bool(x >= y)


def _assign_value(t: type | None, key: str, value: Any) -> Any:
    """Convert ``value`` to ``t``, the type of entry ``key`` (scripts never change an entry's type)."""
    if t is None or t is object:
        return value
    if isinstance(value, str) and t is not str:
        try:
            return convert(t, value)
        except (ValueError, TypeError) as exc:
            raise ScriptError(f"cannot assign {value!r} to {key} ({t.__name__}): {exc}") from None
    if t is float and _is_number(value):
        return float(value)
    if t is int and _is_number(value):
        if isinstance(value, float) and not value.is_integer():
            raise ScriptError(f"cannot assign {value!r} to the integer entry {key}")
        return int(value)
    if t is bool and _is_number(value):
        if value in (0, 1):
            return bool(value)
        raise ScriptError(f"cannot assign {value!r} to the boolean entry {key}")
    if t is str and not isinstance(value, str):
        raise ScriptError(f"cannot assign {_text(value)!r} to the string entry {key}")
    return value


# -- parsing ----------------------------------------------------------------------------------
class _Parser:
    def __init__(self, src: str, enums: dict[str, int]) -> None:
        self.src = src
        self.enums = enums
        self.tokens = _tokenize(src)
        self.i = 0

    def peek(self) -> tuple[str, str, int]:
        return self.tokens[self.i]

    def take(self) -> tuple[str, str, int]:
        t = self.tokens[self.i]
        self.i += 1
        return t

    def error(self, message: str, tok: tuple[str, str, int] | None = None) -> ScriptError:
        t = tok if tok is not None else self.peek()
        return ScriptError(message, t[2], self.src)

    def expect(self, text: str) -> None:
        t = self.take()
        if t[1] != text or t[0] not in ("op",):
            raise self.error(f"expected {text!r}, found {t[1] or 'the end'!r}", t)

    def script(self) -> Eval:
        statements: list[Eval] = []
        while True:
            while self.peek()[1] == ";" and self.peek()[0] == "op":
                self.take()
            if self.peek()[0] == "end":
                break
            statements.append(self.assignment())
            t = self.peek()
            if t[0] == "end":
                break
            if t[1] != ";":
                raise self.error(f"unexpected {t[1]!r}", t)
        if not statements:
            raise ScriptError("empty script", 1, self.src)
        if len(statements) == 1:
            return statements[0]
        body = tuple(statements)

        def run(bb: Blackboard) -> Any:
            v = None
            for st in body:
                v = st(bb)
            return v

        return run

    def assignment(self) -> Eval:
        start = self.peek()
        lhs = self.ternary()
        t = self.peek()
        if t[0] == "op" and t[1] in _ASSIGN:
            if start[0] != "name" or self.tokens[self.i - 1] is not start:
                raise self.error(f"the left side of {t[1]} must be a blackboard entry", t)
            self.take()
            rhs = self.assignment()
            return self._assign(start[1], t[1], rhs)
        return lhs

    def _assign(self, name: str, op: str, rhs: Eval) -> Eval:
        root = name.startswith("@")
        key = name[1:] if root else name
        if key in self.enums:
            raise ScriptError(f"{key} is an enum and cannot be assigned", None, self.src)
        combine = _arith(op[0]) if op not in (":=", "=") else None

        def run(bb: Blackboard) -> Any:
            target = _root(bb) if root else bb
            value = rhs(target)
            t = target.entry_type(key)
            if t is None and key not in target:
                if op != ":=":
                    raise ScriptError(f"the blackboard entry {key} does not exist yet; create it with :=")
                t = str if isinstance(value, str) else bool if isinstance(value, bool) else float
                if not isinstance(value, str | bool | int | float):
                    t = object
                target.declare(key, t, origin="a script")
            if combine is not None:
                try:
                    old = target[key]
                except KeyError:
                    raise ScriptError(f"{key} holds no value") from None
                value = combine(old, value)
            value = _assign_value(t, key, value)
            try:
                target.set(key, value)
            except BlackboardError as exc:
                raise ScriptError(str(exc)) from None
            return value

        return run

    def ternary(self) -> Eval:
        cond = self.binary(1)
        t = self.peek()
        if t[0] == "op" and t[1] == "?":
            self.take()
            then = self.ternary()
            self.expect(":")
            other = self.ternary()

            def choose(bb: Blackboard) -> Any:
                c = cond(bb)
                ok = len(c) > 0 if isinstance(c, str) else truthy(c)
                return then(bb) if ok else other(bb)

            return choose
        return cond

    def binary(self, level: int) -> Eval:
        if level > 8:
            return self.unary()
        lhs = self.binary(level + 1)
        if level == _COMPARISON:
            ops: list[str] = []
            operands = [lhs]
            while (t := self.peek())[0] == "op" and _BINARY.get(t[1]) == _COMPARISON:
                self.take()
                ops.append(t[1])
                operands.append(self.binary(level + 1))
            return lhs if not ops else self._chain(tuple(ops), tuple(operands))
        while (t := self.peek())[0] == "op" and _BINARY.get(t[1]) == level:
            self.take()
            rhs = self.binary(level + 1)
            lhs = self._combine(t[1], lhs, rhs)
        return lhs

    def _chain(self, ops: tuple[str, ...], operands: tuple[Eval, ...]) -> Eval:
        enums = self.enums
        if len(ops) == 1:
            op, lhs, rhs = ops[0], operands[0], operands[1]
            const = getattr(rhs, "const", _NONE)
            if const is not _NONE:
                return lambda bb: _compare(op, lhs(bb), const, enums)
            return lambda bb: _compare(op, lhs(bb), rhs(bb), enums)

        def run(bb: Blackboard) -> bool:
            a = operands[0](bb)
            for op, f in zip(ops, operands[1:], strict=True):
                b = f(bb)
                if not _compare(op, a, b, enums):
                    return False
                a = b
            return True

        return run

    def _combine(self, op: str, lhs: Eval, rhs: Eval) -> Eval:
        if op == "&&":
            return lambda bb: truthy(lhs(bb)) and truthy(rhs(bb))
        if op == "||":
            return lambda bb: truthy(lhs(bb)) or truthy(rhs(bb))
        apply = _arith(op)
        return lambda bb: apply(lhs(bb), rhs(bb))

    def unary(self) -> Eval:
        t = self.peek()
        if t[0] == "op" and t[1] in ("-", "!", "~"):
            self.take()
            inner = self.unary()
            op = t[1]

            def run(bb: Blackboard) -> Any:
                v = inner(bb)
                if not _is_number(v):
                    raise ScriptError(f"operator {op} is not defined for {_text(v)!r}")
                if op == "-":
                    return -v
                if op == "!":
                    return not truthy(v)
                return ~_as_int(v, "~")

            return run
        return self.primary()

    def primary(self) -> Eval:
        t = self.take()
        kind, text, _col = t
        if kind == "hex":
            return _const(int(text, 16))
        if kind == "num":
            v: Any = int(text) if text.isdigit() else float(text)
            return _const(v)
        if kind == "str":
            return _const(text[1:-1])
        if kind == "name":
            if text == "true":
                return _const(True)
            if text == "false":
                return _const(False)
            if text in self.enums:
                return _const(self.enums[text])
            return _name(text)
        if kind == "op" and text == "(":
            inner = self.assignment()
            self.expect(")")
            return inner
        if kind == "end":
            raise self.error("unexpected end of the script", t)
        raise self.error(f"unexpected {text!r}", t)


_NONE = object()


def _const(v: Any) -> Eval:
    def value(bb: Blackboard) -> Any:
        return v

    value.const = v  # type: ignore[attr-defined]  # lets comparisons inline constants
    return value


def _name(text: str) -> Eval:
    if text.startswith("@"):
        key = text[1:]

        def read_root(bb: Blackboard) -> Any:
            try:
                return _root(bb)[key]
            except KeyError:
                raise ScriptError(f"variable not found: @{key}") from None

        return read_root

    def read(bb: Blackboard) -> Any:
        try:
            return bb[text]
        except KeyError:
            raise ScriptError(f"variable not found: {text}") from None

    return read
