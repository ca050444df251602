"""Coefficient expressions: safe arithmetic in named parameters, parsed once and never ``eval``-ed.

A coefficient theta(p) of an affine parametric operator (:mod:`squeal.affine`) is written as text
in the operator's parameters, e.g. ``"mu * direction(Omega)"``, ``"Omega_ref / Omega - 1"`` or
``"(Omega / Omega_ref)**2 - 1"``. The text is parsed by Python's :mod:`ast` into a tree that may
hold only

* numbers (int, float, complex such as ``2j``; no booleans),
* parameter names (checked against the declared ones when they are given) and named constants
  (substituted at parse time),
* ``+ - * / **`` and parentheses, unary ``+ -``,
* the functions of :data:`FUNCTIONS`: ``sqrt``, ``exp``, ``log``, ``abs`` and ``direction``
  (``direction(x)`` = -1 for x < 0, else +1: the direction of sliding d = sign(Omega) with the
  convention d = +1 at Omega = 0 of ``docs/formulation.md``, section 'Friction signs').

The tree is turned into nested closures, so evaluating a coefficient costs a few function calls
and no parsing. Anything else (attributes, subscripts, comparisons, calls of other names, keyword
arguments, strings) is refused with :class:`ExpressionError` naming the text and the offending
part. Expressions combine by ``*``, ``+`` and ``-`` (``Expression.parameter("mu") * 2.0``) with
constants folded, so the text of a combined coefficient stays readable.

This module uses the standard library only: the FMU build (:mod:`fmu.build`) ships this very file
inside the FMU, where the frozen terms' coefficients are evaluated without squeal installed.
"""

from __future__ import annotations

import ast
import cmath
import copy
import difflib
import math
from collections.abc import Iterable, Mapping

try:
    from .errors import SquealError as _ErrorBase
except ImportError:  # loaded on its own inside an FMU (fmu/build.py copies this file)
    _ErrorBase = ValueError

__all__ = ["Expression", "ExpressionError", "FUNCTIONS", "as_expression"]


class ExpressionError(_ErrorBase):
    """A coefficient expression is malformed, names an unknown parameter or cannot be evaluated."""


def _direction(x):
    if isinstance(x, complex):
        raise ExpressionError(f"direction() of a complex value {x}")
    return -1.0 if x < 0 else 1.0


def _sqrt(x):
    return cmath.sqrt(x) if isinstance(x, complex) or x < 0 else math.sqrt(x)


def _log(x):
    return cmath.log(x) if isinstance(x, complex) or x <= 0 else math.log(x)


def _exp(x):
    return cmath.exp(x) if isinstance(x, complex) else math.exp(x)


#: The functions an expression may call (one positional argument each).
FUNCTIONS = {"sqrt": _sqrt, "exp": _exp, "log": _log, "abs": abs, "direction": _direction}

_BINARY = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}
_UNARY = {ast.UAdd: "+", ast.USub: "-"}


def _number(value):
    """*value* as float or complex (ints too: no unbounded integer arithmetic such as 10**10**10)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, complex)):
        raise ExpressionError(f"not a number: {value!r}")
    return complex(value) if isinstance(value, complex) else float(value)


def _fold(node: ast.AST) -> ast.AST:
    """Constant folding of a checked tree, plus the identities 1*x, x*1, 0+x, x+0, x-0, x/1, x**1."""
    if isinstance(node, ast.BinOp):
        left, right = _fold(node.left), _fold(node.right)
        lc = left.value if isinstance(left, ast.Constant) else None
        rc = right.value if isinstance(right, ast.Constant) else None
        op = type(node.op)
        if lc is not None and rc is not None:
            try:
                return ast.Constant(_compile(ast.BinOp(left, node.op, right))({}))
            except ExpressionError:
                pass  # e.g. 1/0: left for evaluation to report
        if op is ast.Mult:
            if lc == 1:
                return right
            if rc == 1:
                return left
        if op is ast.Add:
            if lc == 0:
                return right
            if rc == 0:
                return left
        if op is ast.Sub and rc == 0:
            return left
        if op is ast.Div and rc == 1:
            return left
        if op is ast.Pow and rc == 1:
            return left
        return ast.BinOp(left, node.op, right)
    if isinstance(node, ast.UnaryOp):
        operand = _fold(node.operand)
        if isinstance(operand, ast.Constant):
            return ast.Constant(_compile(ast.UnaryOp(node.op, operand))({}))
        if isinstance(node.op, ast.UAdd):
            return operand
        return ast.UnaryOp(node.op, operand)
    if isinstance(node, ast.Call):
        args = [_fold(a) for a in node.args]
        call = ast.Call(node.func, args, [])
        if all(isinstance(a, ast.Constant) for a in args):
            try:
                return ast.Constant(_compile(call)({}))
            except ExpressionError:
                pass
        return call
    return node


class _SignedConstants(ast.NodeTransformer):
    """Negative real constants as unary minus, so that the text keeps ``(-2.0) ** x`` apart from ``-2.0 ** x``."""

    def visit_Constant(self, node):
        v = node.value
        if isinstance(v, float) and (v < 0 or (v == 0 and math.copysign(1.0, v) < 0)):
            return ast.UnaryOp(ast.USub(), ast.Constant(-v))
        return node


def _for_text(tree: ast.AST) -> ast.AST:
    """A copy of *tree* whose ``ast.unparse`` reads back as the same expression."""
    return _SignedConstants().visit(copy.deepcopy(tree))


def _check(node: ast.AST, text: str, names: set, allowed: frozenset | None, constants: Mapping[str, complex]) -> ast.AST:
    """The checked tree of *node* with named constants substituted; collects parameter names."""
    if isinstance(node, ast.Expression):
        return _check(node.body, text, names, allowed, constants)
    if isinstance(node, ast.Constant):
        try:
            return ast.Constant(_number(node.value))
        except ExpressionError:
            raise ExpressionError(f"coefficient '{text}': {node.value!r} is not a number") from None
    if isinstance(node, ast.Name):
        if node.id in constants:
            return ast.Constant(_number(constants[node.id]))
        if node.id in FUNCTIONS:
            raise ExpressionError(f"coefficient '{text}': function '{node.id}' used without an argument")
        if allowed is not None and node.id not in allowed:
            near = difflib.get_close_matches(node.id, sorted(allowed | set(constants)), n=1, cutoff=0.0)
            hint = f" (did you mean '{near[0]}'?)" if near else ""
            raise ExpressionError(f"coefficient '{text}' names undeclared parameter '{node.id}'{hint}; "
                                  f"declared: {sorted(allowed)}")
        names.add(node.id)
        return ast.Name(node.id, ast.Load())
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        return ast.BinOp(_check(node.left, text, names, allowed, constants), node.op,
                         _check(node.right, text, names, allowed, constants))
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        return ast.UnaryOp(node.op, _check(node.operand, text, names, allowed, constants))
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
            what = node.func.id if isinstance(node.func, ast.Name) else ast.unparse(node.func)
            raise ExpressionError(f"coefficient '{text}': '{what}' is not an allowed function; allowed: {sorted(FUNCTIONS)}")
        if node.keywords or len(node.args) != 1 or isinstance(node.args[0], ast.Starred):
            raise ExpressionError(f"coefficient '{text}': {node.func.id}() takes exactly one positional argument")
        return ast.Call(ast.Name(node.func.id, ast.Load()), [_check(node.args[0], text, names, allowed, constants)], [])
    part = ast.unparse(node) if isinstance(node, ast.AST) else repr(node)
    raise ExpressionError(f"coefficient '{text}': '{part}' is not allowed (only numbers, parameter names, + - * / **, "
                          f"parentheses and {', '.join(sorted(FUNCTIONS))})")


def _compile(node: ast.AST):
    """Nested closures evaluating a checked tree at a mapping of parameter values."""
    if isinstance(node, ast.Constant):
        c = node.value
        return lambda v: c
    if isinstance(node, ast.Name):
        name = node.id

        def get(v):
            try:
                return v[name]
            except KeyError:
                raise ExpressionError(f"no value for parameter '{name}'") from None
        return get
    if isinstance(node, ast.UnaryOp):
        f = _compile(node.operand)
        return (lambda v: -f(v)) if isinstance(node.op, ast.USub) else f
    if isinstance(node, ast.Call):
        fn, f = FUNCTIONS[node.func.id], _compile(node.args[0])

        def call(v):
            try:
                return fn(f(v))
            except (ValueError, OverflowError) as exc:
                if isinstance(exc, ExpressionError):
                    raise
                raise ExpressionError(f"{node.func.id}() failed: {exc}") from None
        return call
    a, b = _compile(node.left), _compile(node.right)
    op = type(node.op)
    if op is ast.Add:
        return lambda v: a(v) + b(v)
    if op is ast.Sub:
        return lambda v: a(v) - b(v)
    if op is ast.Mult:
        return lambda v: a(v) * b(v)

    if op is ast.Div:
        def div(v):
            den = b(v)
            if den == 0:
                raise ExpressionError(f"division by zero in '{ast.unparse(node)}'")
            return a(v) / den
        return div

    def power(v):
        try:
            return a(v) ** b(v)
        except (ZeroDivisionError, OverflowError) as exc:
            raise ExpressionError(f"'{ast.unparse(node)}': {exc}") from None
    return power


class Expression:
    """A parsed coefficient: ``Expression("Omega_ref / Omega - 1", parameters=("Omega",), constants={"Omega_ref": 1.0})``.

    Parameters
    ----------
    text : str or number
        The expression (see the module docstring for what it may hold). A number gives a constant.
    parameters : iterable of str, optional
        The declared parameter names; a name outside them (and outside *constants*) is refused
        with the nearest declared name. ``None``: any name is a parameter.
    constants : mapping, optional
        Named constants, substituted at parse time (e.g. ``Omega_ref``, ``f_ref``, ``pi``).

    Attributes
    ----------
    text : str
        The canonical text (constants substituted and folded), the form stored in files.
    parameters : frozenset of str
        The parameter names the expression depends on.
    """

    __slots__ = ("text", "parameters", "_tree", "_fn", "_value")

    def __init__(self, text, parameters: Iterable[str] | None = None, constants: Mapping[str, complex] | None = None):
        if isinstance(text, Expression):
            tree = text._tree
            if parameters is not None and not text.parameters <= set(parameters):
                bad = sorted(text.parameters - set(parameters))[0]
                raise ExpressionError(f"coefficient '{text.text}' names undeclared parameter '{bad}'")
        elif not isinstance(text, str):
            tree = ast.Constant(_number(text))
        else:
            if not text.strip():
                raise ExpressionError("empty coefficient expression")
            try:
                parsed = ast.parse(text.strip(), mode="eval")
            except SyntaxError as exc:
                raise ExpressionError(f"coefficient '{text}' is not an arithmetic expression: {exc.msg}") from None
            allowed = None if parameters is None else frozenset(parameters)
            tree = _fold(_check(parsed, text, set(), allowed, dict(constants or {})))
        self._set(tree)

    def _set(self, tree: ast.AST) -> None:
        self._tree = tree
        self.text = ast.unparse(_for_text(tree))
        calls = {id(n.func) for n in ast.walk(tree) if isinstance(n, ast.Call)}
        self.parameters = frozenset(n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and id(n) not in calls)
        self._fn = _compile(tree)
        self._value = tree.value if isinstance(tree, ast.Constant) else None

    # ------------------------------------------------------------------ construction
    @classmethod
    def constant(cls, value) -> "Expression":
        """The constant *value* (int, float or complex)."""
        return cls(value)

    @classmethod
    def parameter(cls, name: str) -> "Expression":
        """The parameter *name* itself (an identifier)."""
        if not isinstance(name, str) or not name.isidentifier() or name in FUNCTIONS:
            raise ExpressionError(f"parameter name {name!r} is not an identifier (or is a function name)")
        return cls(name)

    def _combine(self, other, op: ast.operator, swap: bool = False) -> "Expression":
        other = as_expression(other)
        left, right = (other, self) if swap else (self, other)
        out = Expression.__new__(Expression)
        out._set(_fold(ast.BinOp(left._tree, op, right._tree)))
        return out

    def __mul__(self, other):
        return self._combine(other, ast.Mult())

    def __rmul__(self, other):
        return self._combine(other, ast.Mult(), swap=True)

    def __add__(self, other):
        return self._combine(other, ast.Add())

    def __radd__(self, other):
        return self._combine(other, ast.Add(), swap=True)

    def __sub__(self, other):
        return self._combine(other, ast.Sub())

    def __rsub__(self, other):
        return self._combine(other, ast.Sub(), swap=True)

    def __neg__(self):
        return self._combine(-1, ast.Mult(), swap=True)

    # ------------------------------------------------------------------ use
    @property
    def is_constant(self) -> bool:
        return self._value is not None

    @property
    def value(self):
        """The value of a constant expression (``None`` when it depends on parameters)."""
        return self._value

    def __call__(self, values: Mapping[str, complex]):
        """theta(p): the value at the parameter values *values* (a mapping name -> number)."""
        return self._fn(values)

    def substitute(self, values: Mapping[str, complex]) -> "Expression":
        """The expression with the parameters in *values* replaced by numbers (and folded)."""
        return Expression(self.text, constants=values)

    def __eq__(self, other):
        return isinstance(other, Expression) and other.text == self.text

    def __hash__(self):
        return hash(self.text)

    def __repr__(self):
        return f"Expression({self.text!r})"

    def __str__(self):
        return self.text

    def __reduce__(self):  # pickles by text (closures do not pickle)
        return (Expression, (self.text,))


def as_expression(x, parameters: Iterable[str] | None = None) -> Expression:
    """*x* as an :class:`Expression` (an expression, its text, or a number)."""
    return x if isinstance(x, Expression) and parameters is None else Expression(x, parameters)
