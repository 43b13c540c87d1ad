"""The condition language: a small, safe subset of Python expressions.

Allowed: literals (numbers, strings, True/False/None), names (dotted for another device's
variable, ``Axis.Position``), ``and``/``or``/``not``, comparisons (chained), ``+ - * / %``,
unary ``-``/``+`` and the functions ``abs``, ``min``, ``max``. Everything else is rejected with
the position of the offending token. Parsing happens once; the result is a tree of closures,
so evaluating costs microseconds and nothing is ever passed to ``eval``.
"""

from __future__ import annotations

import ast
import operator
import warnings
from collections.abc import Callable, Iterable, Mapping
from typing import Any

__all__ = ["CompiledExpression", "ConditionError", "compile_expression"]

Evaluator = Callable[[Mapping[str, Any]], Any]



def _numeric(op: Callable[[Any, Any], Any]) -> Callable[[Any, Any], Any]:
    """Arithmetic on numbers only: ``'x' * 10**11`` or an array times a count would allocate
    without bound (and ``%`` would format strings); a non-number is a TypeError, i.e. False."""

    def apply(a: Any, b: Any) -> Any:
        if not (isinstance(a, int | float) and isinstance(b, int | float)):
            raise TypeError(f"arithmetic needs numbers, not {type(a).__name__} and {type(b).__name__}")
        return op(a, b)

    return apply


_BINARY: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: _numeric(operator.add),
    ast.Sub: _numeric(operator.sub),
    ast.Mult: _numeric(operator.mul),
    ast.Div: _numeric(operator.truediv),
    ast.Mod: _numeric(operator.mod),
}
_COMPARE: dict[type, Callable[[Any, Any], Any]] = {
    ast.Eq: operator.eq,
    ast.NotEq: operator.ne,
    ast.Lt: operator.lt,
    ast.LtE: operator.le,
    ast.Gt: operator.gt,
    ast.GtE: operator.ge,
}
_FUNCTIONS: dict[str, Callable[..., Any]] = {"abs": abs, "min": min, "max": max}
_MAX_LENGTH = 2000
_MAX_DEPTH = 50  # nesting of the syntax tree: evaluation recurses as deep, wherever it is called from


class ConditionError(ValueError):
    """A condition expression that is not in the language, or names something unknown.

    ``offset`` is the 0-based character position of the offending token in ``source``.
    """

    def __init__(self, message: str, source: str = "", offset: int = 0) -> None:
        self.reason = message
        self.source = source
        self.offset = offset
        where = f" at column {offset + 1}" if source else ""
        super().__init__(f"{message}{where}: {source!r}" if source else message)


class CompiledExpression:
    """A parsed expression; call it with a mapping of names to values to evaluate it."""

    __slots__ = ("source", "names", "_fn")

    def __init__(self, source: str, names: frozenset[str], fn: Evaluator) -> None:
        self.source = source
        self.names = names
        self._fn = fn

    def __call__(self, env: Mapping[str, Any]) -> Any:
        return self._fn(env)

    def truth(self, env: Mapping[str, Any]) -> bool:
        """Evaluate as a condition: any error in evaluation (missing value, type) is False."""
        try:
            return bool(self._fn(env))
        except (KeyError, TypeError, ValueError, ArithmeticError, RecursionError):
            return False

    def __repr__(self) -> str:
        return f"CompiledExpression({self.source!r})"


def _dotted_name(node: ast.AST) -> str | None:
    parts: list[str] = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name):
        parts.append(node.id)
        return ".".join(reversed(parts))
    return None


class _Compiler:
    def __init__(self, source: str, resolve: Callable[[str], str | None] | None) -> None:
        self.source = source
        self.resolve = resolve
        self.names: set[str] = set()
        self._depth = 0
        self._line_starts = [0]
        for i, ch in enumerate(source):
            if ch == "\n":
                self._line_starts.append(i + 1)

    def error(self, message: str, node: ast.AST) -> ConditionError:
        line = getattr(node, "lineno", 1)
        col = getattr(node, "col_offset", 0)
        offset = self._line_starts[min(line, len(self._line_starts)) - 1] + col
        return ConditionError(message, self.source, offset)

    def compile(self, node: ast.AST) -> Evaluator:
        method = getattr(self, "_" + type(node).__name__, None)
        if method is None:
            raise self.error(f"{type(node).__name__} is not allowed in a condition", node)
        if self._depth >= _MAX_DEPTH:
            raise self.error(f"expression is nested too deeply (more than {_MAX_DEPTH} levels)", node)
        self._depth += 1
        try:
            fn: Evaluator = method(node)
        finally:
            self._depth -= 1
        return fn

    def _Constant(self, node: ast.Constant) -> Evaluator:
        value = node.value
        if not isinstance(value, bool | int | float | str) and value is not None:
            raise self.error(f"literal {value!r} is not allowed", node)
        return lambda env: value

    def _name(self, name: str, node: ast.AST) -> Evaluator:
        if name in ("True", "False", "None"):
            raise self.error(f"{name} cannot be used as a name", node)
        if any(part.startswith("__") for part in name.split(".")):
            raise self.error(f"name {name!r} is not allowed (no dunder names)", node)
        key = name
        if self.resolve is not None:
            resolved = self.resolve(name)
            if resolved is None:
                raise self.error(f"unknown name {name!r}", node)
            key = resolved
        self.names.add(key)
        return lambda env: env[key]

    def _Name(self, node: ast.Name) -> Evaluator:
        return self._name(node.id, node)

    def _Attribute(self, node: ast.Attribute) -> Evaluator:
        name = _dotted_name(node)
        if name is None:
            raise self.error("only dotted names may use '.'", node)
        return self._name(name, node)

    def _BoolOp(self, node: ast.BoolOp) -> Evaluator:
        parts = [self.compile(v) for v in node.values]
        if isinstance(node.op, ast.And):
            return lambda env: all(p(env) for p in parts)
        return lambda env: any(p(env) for p in parts)

    def _UnaryOp(self, node: ast.UnaryOp) -> Evaluator:
        operand = self.compile(node.operand)
        if isinstance(node.op, ast.Not):
            return lambda env: not operand(env)
        if isinstance(node.op, ast.USub):
            return lambda env: -operand(env)
        if isinstance(node.op, ast.UAdd):
            return lambda env: +operand(env)
        raise self.error(f"operator {type(node.op).__name__} is not allowed", node)

    def _BinOp(self, node: ast.BinOp) -> Evaluator:
        op = _BINARY.get(type(node.op))
        if op is None:
            raise self.error(f"operator {type(node.op).__name__} is not allowed", node)
        left, right = self.compile(node.left), self.compile(node.right)
        return lambda env: op(left(env), right(env))

    def _Compare(self, node: ast.Compare) -> Evaluator:
        ops = []
        for op_node in node.ops:
            op = _COMPARE.get(type(op_node))
            if op is None:
                raise self.error(f"comparison {type(op_node).__name__} is not allowed", node)
            ops.append(op)
        operands = [self.compile(node.left), *(self.compile(c) for c in node.comparators)]
        if len(ops) == 1:
            first, second, only = operands[0], operands[1], ops[0]
            return lambda env: only(first(env), second(env))

        def chained(env: Mapping[str, Any]) -> bool:
            left = operands[0](env)
            for op, operand in zip(ops, operands[1:], strict=True):
                right = operand(env)
                if not op(left, right):
                    return False
                left = right
            return True

        return chained

    def _Call(self, node: ast.Call) -> Evaluator:
        if not isinstance(node.func, ast.Name) or node.func.id not in _FUNCTIONS:
            raise self.error("only abs(), min() and max() may be called", node)
        if node.keywords:
            raise self.error("keyword arguments are not allowed", node)
        if not node.args or any(isinstance(a, ast.Starred) for a in node.args):
            raise self.error(f"{node.func.id}() needs plain arguments", node)
        if node.func.id == "abs" and len(node.args) != 1:
            raise self.error("abs() takes exactly one argument", node)
        if node.func.id in ("min", "max") and len(node.args) < 2:
            raise self.error(f"{node.func.id}() needs at least two arguments", node)
        fn = _FUNCTIONS[node.func.id]
        args = [self.compile(a) for a in node.args]
        return lambda env: fn(*(a(env) for a in args))


def compile_expression(
    source: str, names: Iterable[str] | Mapping[str, str] | None = None
) -> CompiledExpression:
    """Parse ``source`` once into a fast evaluator.

    ``names``: None accepts every name; an iterable accepts only those names; a mapping accepts
    its keys and evaluates each as the value it maps to (aliases to canonical keys).
    Raises ConditionError (with ``offset``) for anything outside the language.
    """
    if not isinstance(source, str):
        raise ConditionError(f"a condition must be a string, not {type(source).__name__}")
    if not source.strip():
        raise ConditionError("a condition cannot be empty", source, 0)
    if len(source) > _MAX_LENGTH:
        raise ConditionError(f"a condition is limited to {_MAX_LENGTH} characters", source, _MAX_LENGTH)
    if "\x00" in source:
        raise ConditionError("a condition cannot contain NUL characters", source, source.index("\x00"))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            tree = ast.parse(source.strip(), mode="eval")
    except SyntaxError as exc:
        offset = max((exc.offset or 1) - 1, 0)
        raise ConditionError(f"syntax error ({exc.msg})", source, offset) from None
    except (ValueError, RecursionError, MemoryError) as exc:
        raise ConditionError(f"cannot parse ({exc})", source, 0) from None
    resolve: Callable[[str], str | None] | None
    if names is None:
        resolve = None
    elif isinstance(names, Mapping):
        resolve = names.get
    else:
        allowed = frozenset(names)
        resolve = lambda n: n if n in allowed else None  # noqa: E731
    compiler = _Compiler(source.strip(), resolve)
    try:
        fn = compiler.compile(tree.body)
    except RecursionError:
        raise ConditionError("expression is nested too deeply", source, 0) from None
    return CompiledExpression(source, frozenset(compiler.names), fn)
