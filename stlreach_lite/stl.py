r"""Signal temporal logic: formula trees, a text syntax, and quantitative robustness.

Robustness follows the paper (section 2.1) on a signal sampled every ``dt`` seconds, sample ``k``
at time ``k * dt``:

- eq. (stl_pred): ``rho(x, t, pi(x(t)) >= c) = pi(x(t)) - c``. Our predicates are written
  ``a . x <= b``, so ``rho = b - a . x(t)``; a box is the conjunction of its faces
  (:mod:`stlreach_lite.regions`), ``rho = -h_box(x(t))``.
- eq. (stl_neg): ``rho(not phi) = -rho(phi)``.
- eq. (stl_and): ``rho(phi1 and phi2) = min(rho1, rho2)``; ``or`` is ``max``.
- eq. (stl_until):
  ``rho(phi1 U_[a,b] phi2, t) = max_{t' in [t+a, t+b]} min(rho2(t'), min_{t'' in [t, t']} rho1(t''))``.
  ``F_[a,b] phi = true U_[a,b] phi`` gives ``max_{t' in [t+a,t+b]} rho(phi, t')`` and
  ``G_[a,b] phi = not F_[a,b] not phi`` gives the ``min``.

.. warning:: stlpy 0.3.0 (the PyPI release) implements ``until`` differently: it asks ``phi1``
   only on ``[t + a, t' - 1]``, i.e. it skips ``[t, t + a)`` and the switching instant ``t'``
   itself. The two definitions coincide when ``a = 0`` and ``rho1 >= rho2`` pointwise (for example
   ``phi1 = phi2 or psi``), and in general they differ. :func:`to_stlpy` builds stlpy's own
   ``until``; do not compare the two on ``U`` outside that case.

Text syntax (``str(formula)`` prints it back and ``parse(str(f)) == f``)::

    F[0,5](G[0,2] T1 | G[0,2] T2) & G[0,10] !O & F[0,10] goal
    (!D1 U[0,20] K1) & px - 0.5*vy <= 3

``|`` binds loosest, then ``&``, then ``U[a,b]`` (right-associative), then the prefix operators
``!``, ``F[a,b]`` and ``G[a,b]``. ``F``, ``G`` and ``U`` are operators only when ``[`` follows, so a
region may still be called ``G``. Names are regions (resolved against a dictionary of
:class:`~stlreach_lite.regions.Box`) unless they are state variables (``px py vx vy`` or ``x0 x1
...``) inside a linear predicate. Intervals are in seconds, non-negative, ``a <= b``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .regions import Box

__all__ = [
    "Formula",
    "Predicate",
    "InRegion",
    "Not",
    "And",
    "Or",
    "Eventually",
    "Always",
    "Until",
    "STLSyntaxError",
    "parse",
    "robustness",
    "robustness_trace",
    "robustness_bounds",
    "violation_time",
    "required_steps",
    "to_stlpy",
    "STATE_NAMES",
]

STATE_NAMES = ("px", "py", "vx", "vy")


def state_name(index: int) -> str:
    """The name of state ``index`` (``px``, ``py``, ``vx``, ``vy``, then ``x4``, ...)."""
    return STATE_NAMES[index] if index < len(STATE_NAMES) else f"x{index}"


def state_index(name: str) -> int | None:
    """The index of a state name (``px``, ..., or ``x<i>``), or ``None`` if it is none."""
    if name in STATE_NAMES:
        return STATE_NAMES.index(name)
    match = re.fullmatch(r"x(\d+)", name)
    return int(match.group(1)) if match else None


def format_number(value: float) -> str:
    """A number as the parser reads it back exactly: integers without ``.0``."""
    value = float(value)
    if value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return repr(value)


def check_interval(a: float, b: float) -> tuple[float, float]:
    """A time window ``[a, b]`` as floats, or a ``ValueError`` unless ``0 <= a <= b`` and both are finite."""
    a, b = float(a), float(b)
    interval = f"interval [{format_number(a)},{format_number(b)}]"
    if not (math.isfinite(a) and math.isfinite(b)):
        raise ValueError(f"{interval}: bounds must be finite")
    if a < 0 or b < 0:
        raise ValueError(f"{interval}: bounds must be non-negative, got {format_number(min(a, b))}")
    if a > b:
        raise ValueError(f"{interval}: lower bound {format_number(a)} is greater than upper bound {format_number(b)}")
    return a, b


class Formula:
    """Base class of the formula tree. Nodes are immutable and compare by value."""

    def __and__(self, other: Formula) -> Formula:
        left = self.children if isinstance(self, And) else (self,)
        right = other.children if isinstance(other, And) else (other,)
        return And(left + right)

    def __or__(self, other: Formula) -> Formula:
        left = self.children if isinstance(self, Or) else (self,)
        right = other.children if isinstance(other, Or) else (other,)
        return Or(left + right)

    def __invert__(self) -> Formula:
        return Not(self)

    def horizon(self) -> float:
        """Seconds of signal after ``t`` that ``rho(., t, phi)`` depends on."""
        raise NotImplementedError

    def state_dim(self) -> int:
        """The smallest state dimension the formula can be evaluated on."""
        raise NotImplementedError

    def nnf(self) -> Formula:
        """Negation normal form: ``not`` only on predicates and regions (same robustness)."""
        raise NotImplementedError

    def regions(self) -> dict[str, Box]:
        """The named regions the formula refers to."""
        found: dict[str, Box] = {}
        stack: list[Formula] = [self]
        while stack:
            node = stack.pop()
            if isinstance(node, InRegion):
                found[node.name] = node.box
            stack.extend(children(node))
        return found

    def __str__(self) -> str:
        return _to_text(self)


@dataclass(frozen=True, eq=True)
class Predicate(Formula):
    """``a . x <= b`` with ``a`` stored sparsely as ``((index, coefficient), ...)``, sorted."""

    terms: tuple[tuple[int, float], ...]
    bound: float

    def __post_init__(self) -> None:
        merged: dict[int, float] = {}
        for index, coef in self.terms:
            merged[int(index)] = merged.get(int(index), 0.0) + float(coef)
        terms = tuple(sorted((i, c) for i, c in merged.items() if c != 0.0))
        if not terms:
            raise ValueError("a linear predicate needs at least one non-zero coefficient")
        object.__setattr__(self, "terms", terms)
        object.__setattr__(self, "bound", float(self.bound))

    def vector(self, n: int) -> np.ndarray:
        a = np.zeros(n)
        for index, coef in self.terms:
            a[index] = coef
        return a

    def horizon(self) -> float:
        return 0.0

    def state_dim(self) -> int:
        return self.terms[-1][0] + 1

    def nnf(self) -> Formula:
        return self


@dataclass(frozen=True, eq=True)
class InRegion(Formula):
    """Being inside the named box ``region``."""

    name: str
    box: Box

    def horizon(self) -> float:
        return 0.0

    def state_dim(self) -> int:
        return self.box.state_dim

    def nnf(self) -> Formula:
        return self


@dataclass(frozen=True, eq=True)
class Not(Formula):
    child: Formula

    def horizon(self) -> float:
        return self.child.horizon()

    def state_dim(self) -> int:
        return self.child.state_dim()

    def nnf(self) -> Formula:
        c = self.child
        if isinstance(c, (Predicate, InRegion)):
            return self
        if isinstance(c, Not):
            return c.child.nnf()
        if isinstance(c, And):
            return Or(tuple(Not(x).nnf() for x in c.children))
        if isinstance(c, Or):
            return And(tuple(Not(x).nnf() for x in c.children))
        if isinstance(c, Eventually):
            return Always(Not(c.child).nnf(), c.a, c.b)
        if isinstance(c, Always):
            return Eventually(Not(c.child).nnf(), c.a, c.b)
        raise ValueError(
            f"!({c}) has no negation normal form here: the negation of an until needs a release "
            "operator, which this package does not have; rewrite the specification without it"
        )


@dataclass(frozen=True, eq=True)
class _NAry(Formula):
    children: tuple[Formula, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "children", tuple(self.children))
        if len(self.children) < 2:
            raise ValueError(f"{type(self).__name__} needs at least two operands, got {len(self.children)}")

    def horizon(self) -> float:
        return max(c.horizon() for c in self.children)

    def state_dim(self) -> int:
        return max(c.state_dim() for c in self.children)

    def nnf(self) -> Formula:
        return type(self)(tuple(c.nnf() for c in self.children))


class And(_NAry):
    """Conjunction, eq. (stl_and): ``min`` of the operands' robustness."""


class Or(_NAry):
    """Disjunction: ``max`` of the operands' robustness."""


@dataclass(frozen=True, eq=True)
class _Windowed(Formula):
    """A unary temporal operator over the window ``[t + a, t + b]``."""

    child: Formula
    a: float
    b: float

    def __post_init__(self) -> None:
        a, b = check_interval(self.a, self.b)
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)

    def horizon(self) -> float:
        return self.b + self.child.horizon()

    def state_dim(self) -> int:
        return self.child.state_dim()

    def nnf(self) -> Formula:
        return type(self)(self.child.nnf(), self.a, self.b)


class Eventually(_Windowed):
    """``F_[a,b] child``: ``max_{t' in [t+a, t+b]} rho(child, t')``."""


class Always(_Windowed):
    """``G_[a,b] child``: ``min_{t' in [t+a, t+b]} rho(child, t')``."""


@dataclass(frozen=True, eq=True)
class Until(Formula):
    """``left U_[a,b] right``, eq. (stl_until): ``left`` must hold on ``[t, t']``, from ``t`` itself."""

    left: Formula
    right: Formula
    a: float
    b: float

    def __post_init__(self) -> None:
        a, b = check_interval(self.a, self.b)
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)

    def horizon(self) -> float:
        return self.b + max(self.left.horizon(), self.right.horizon())

    def state_dim(self) -> int:
        return max(self.left.state_dim(), self.right.state_dim())

    def nnf(self) -> Formula:
        return Until(self.left.nnf(), self.right.nnf(), self.a, self.b)


def children(node: Formula) -> tuple[Formula, ...]:
    """The direct subformulas of ``node`` (none for an atom)."""
    if isinstance(node, _NAry):
        return node.children
    if isinstance(node, (Not, _Windowed)):
        return (node.child,)
    if isinstance(node, Until):
        return (node.left, node.right)
    return ()


def is_temporal(node: Formula) -> bool:
    """Whether ``node`` holds a temporal operator (``F``, ``G`` or ``U``) anywhere."""
    if isinstance(node, (Eventually, Always, Until)):
        return True
    return any(is_temporal(c) for c in children(node))


# --------------------------------------------------------------------------------------------
# Printing


def _to_text(node: Formula) -> str:
    def wrap(child: Formula) -> str:
        text = _to_text(child)
        return f"({text})" if isinstance(child, (_NAry, Until, Predicate)) else text

    if isinstance(node, InRegion):
        return node.name
    if isinstance(node, Predicate):
        parts = []
        for i, (index, coef) in enumerate(node.terms):
            name = state_name(index)
            magnitude = "" if abs(coef) == 1.0 else f"{format_number(abs(coef))}*"
            sign = "-" if coef < 0 else ""
            if i == 0:
                parts.append(f"{sign}{magnitude}{name}")
            else:
                parts.append(f"{'-' if coef < 0 else '+'} {magnitude}{name}")
        return f"{' '.join(parts)} <= {format_number(node.bound)}"
    if isinstance(node, Not):
        return f"!{wrap(node.child)}"
    if isinstance(node, And):
        return " & ".join(wrap(c) for c in node.children)
    if isinstance(node, Or):
        return " | ".join(wrap(c) for c in node.children)
    if isinstance(node, Eventually):
        return f"F[{format_number(node.a)},{format_number(node.b)}] {wrap(node.child)}"
    if isinstance(node, Always):
        return f"G[{format_number(node.a)},{format_number(node.b)}] {wrap(node.child)}"
    if isinstance(node, Until):
        return f"{wrap(node.left)} U[{format_number(node.a)},{format_number(node.b)}] {wrap(node.right)}"
    raise TypeError(f"not a formula node: {node!r}")


# --------------------------------------------------------------------------------------------
# Parsing


class STLSyntaxError(ValueError):
    """A malformed specification; the message names the token and its column with a caret."""

    def __init__(self, message: str, text: str, column: int, token: str = ""):
        self.text, self.column, self.token = text, column, token
        caret = " " * (column - 1) + "^"
        super().__init__(f"{message} (column {column})\n  {text}\n  {caret}")


_TOKEN = re.compile(
    r"\s*(?:(?P<number>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)"
    r"|(?P<name>[A-Za-z_][A-Za-z0-9_]*)"
    r"|(?P<op><=|>=|<|>|[&|!()\[\],+\-*]))"
)


@dataclass(frozen=True)
class _Tok:
    kind: str  # number, name, op, end
    text: str
    column: int  # 1-based


def _tokenize(text: str) -> list[_Tok]:
    tokens: list[_Tok] = []
    pos = 0
    while True:
        while pos < len(text) and text[pos].isspace():
            pos += 1
        if pos >= len(text):
            break
        match = _TOKEN.match(text, pos)
        if not match or match.end() == pos:
            raise STLSyntaxError(f"unexpected character {text[pos]!r}", text, pos + 1, text[pos])
        kind = match.lastgroup
        start = match.start(kind)
        tokens.append(_Tok(kind, match.group(kind), start + 1))
        pos = match.end()
    tokens.append(_Tok("end", "", len(text) + 1))
    return tokens


class _Parser:

    def __init__(self, text: str, regions: Mapping[str, Box]):
        self.text = text
        self.regions = regions
        self.tokens = _tokenize(text)
        self.i = 0

    # helpers
    @property
    def tok(self) -> _Tok:
        return self.tokens[self.i]

    def peek(self, k: int = 1) -> _Tok:
        return self.tokens[min(self.i + k, len(self.tokens) - 1)]

    def error(self, message: str, tok: _Tok | None = None) -> STLSyntaxError:
        tok = tok or self.tok
        shown = "end of input" if tok.kind == "end" else repr(tok.text)
        return STLSyntaxError(message.format(tok=shown), self.text, tok.column, tok.text)

    def expect(self, text: str) -> _Tok:
        if self.tok.text != text or self.tok.kind == "end":
            raise self.error(f"expected {text!r} but found {{tok}}")
        tok = self.tok
        self.i += 1
        return tok

    def is_temporal(self, letter: str) -> bool:
        return self.tok.kind == "name" and self.tok.text == letter and self.peek().text == "["

    # grammar
    def parse(self) -> Formula:
        if self.tok.kind == "end":
            raise self.error("empty specification")
        formula = self.parse_or()
        if self.tok.kind != "end":
            raise self.error("unexpected {tok}: expected '&', '|', 'U[a,b]' or the end of the specification")
        return formula

    def parse_or(self) -> Formula:
        items = [self.parse_and()]
        while self.tok.text == "|" and self.tok.kind == "op":
            self.i += 1
            items.append(self.parse_and())
        return items[0] if len(items) == 1 else Or(tuple(items))

    def parse_and(self) -> Formula:
        items = [self.parse_until()]
        while self.tok.text == "&" and self.tok.kind == "op":
            self.i += 1
            items.append(self.parse_until())
        return items[0] if len(items) == 1 else And(tuple(items))

    def parse_until(self) -> Formula:
        left = self.parse_unary()
        if self.is_temporal("U"):
            self.i += 1
            a, b = self.parse_interval()
            right = self.parse_until()
            return Until(left, right, a, b)
        return left

    def parse_unary(self) -> Formula:
        tok = self.tok
        if tok.kind == "op" and tok.text == "!":
            self.i += 1
            return Not(self.parse_unary())
        for letter, node in (("F", Eventually), ("G", Always)):
            if self.is_temporal(letter):
                self.i += 1
                a, b = self.parse_interval()
                return node(self.parse_unary(), a, b)
        if self.is_temporal("U"):
            raise self.error("'U[a,b]' at {tok} needs a formula on its left")
        if tok.kind == "op" and tok.text == "(":
            self.i += 1
            inner = self.parse_or()
            if self.tok.text != ")":
                raise self.error("expected ')' to close the '(' at column " f"{tok.column}, found {{tok}}")
            self.i += 1
            return inner
        if self.starts_linear():
            return self.parse_linear()
        if tok.kind == "name":
            self.i += 1
            if tok.text not in self.regions:
                known = ", ".join(sorted(self.regions)) or "none (pass regions={name: Box})"
                raise self.error(f"unknown region {{tok}}; known regions: {known}", tok)
            return InRegion(tok.text, self.regions[tok.text])
        raise self.error("unexpected {tok}: expected a region name, a linear predicate, '(', '!', 'F[a,b]' or 'G[a,b]'")

    def starts_linear(self) -> bool:
        tok = self.tok
        if tok.kind == "number" or (tok.kind == "op" and tok.text == "-"):
            return True
        return (
            tok.kind == "name"
            and state_index(tok.text) is not None
            and self.peek().text in ("*", "+", "-", "<=", ">=", "<", ">")
        )

    def parse_signed_number(self) -> float:
        sign = 1.0
        if self.tok.text in ("-", "+") and self.tok.kind == "op":
            sign = -1.0 if self.tok.text == "-" else 1.0
            self.i += 1
        if self.tok.kind != "number":
            raise self.error("expected a number but found {tok}")
        value = float(self.tok.text)
        self.i += 1
        return sign * value

    def parse_term(self, sign: float) -> tuple[int, float]:
        coef = 1.0
        if self.tok.kind == "number":
            coef = float(self.tok.text)
            self.i += 1
            self.expect("*")
        tok = self.tok
        index = state_index(tok.text) if tok.kind == "name" else None
        if index is None:
            raise self.error(
                "expected a state variable (" + ", ".join(STATE_NAMES) + " or x0, x1, ...) but found {tok}"
            )
        self.i += 1
        return index, sign * coef

    def parse_linear(self) -> Formula:
        start = self.tok
        sign = 1.0
        if self.tok.kind == "op" and self.tok.text == "-":
            sign = -1.0
            self.i += 1
        terms = [self.parse_term(sign)]
        while self.tok.kind == "op" and self.tok.text in ("+", "-"):
            sign = -1.0 if self.tok.text == "-" else 1.0
            self.i += 1
            terms.append(self.parse_term(sign))
        cmp = self.tok
        if cmp.text == "*":
            raise self.error("non-linear term: {tok} after a state variable; predicates are linear, "
                             "like 2*px - py <= 1")
        if cmp.text not in ("<=", ">=", "<", ">"):
            raise self.error("expected '<=' or '>=' after the linear expression, found {tok}")
        self.i += 1
        bound = self.parse_signed_number()
        try:
            if cmp.text in ("<=", "<"):
                return Predicate(tuple(terms), bound)
            return Predicate(tuple((i, -c) for i, c in terms), -bound)
        except ValueError as exc:
            raise self.error(f"{exc}", start) from None

    def parse_interval(self) -> tuple[float, float]:
        open_tok = self.expect("[")
        a = self.parse_signed_number()
        self.expect(",")
        b = self.parse_signed_number()
        self.expect("]")
        try:
            return check_interval(a, b)
        except ValueError as exc:
            raise STLSyntaxError(str(exc), self.text, open_tok.column, "[") from None


def parse(text: str, regions: Mapping[str, Box] | None = None) -> Formula:
    """Parse the text syntax of the module docstring; region names are looked up in ``regions``.

    Raises :class:`STLSyntaxError` (a ``ValueError``) naming the offending token and column.
    """
    if not isinstance(text, str):
        raise TypeError(f"parse() takes the specification as a string, got {type(text).__name__}")
    return _Parser(text, regions or {}).parse()


# --------------------------------------------------------------------------------------------
# Robustness


def whole_steps(seconds: float, dt: float) -> int:
    """``seconds / dt`` as a whole number of samples, or a ``ValueError`` if it is not one."""
    k = round(seconds / dt)
    if abs(k * dt - seconds) > 1e-9 * max(1.0, abs(seconds)):
        raise ValueError(f"time {format_number(seconds)} s is not a whole number of samples at "
                         f"dt = {format_number(dt)} s")
    return int(k)


def required_steps(formula: Formula, dt: float, t: float = 0.0) -> int:
    """Number of samples a signal needs to evaluate ``rho(formula, t)`` at step ``dt``."""
    return whole_steps(t, dt) + whole_steps(formula.horizon(), dt) + 1


def _sliding_max(x: np.ndarray, width: int) -> np.ndarray:
    """``out[i] = max(x[i : i + width])`` in O(len(x)) (van Herk / Gil-Werman)."""
    if width == 1:
        return x.copy()
    n = len(x)
    padded = np.full(-(-n // width) * width, -np.inf)
    padded[:n] = x
    blocks = padded.reshape(-1, width)
    prefix = np.maximum.accumulate(blocks, axis=1).ravel()
    suffix = np.maximum.accumulate(blocks[:, ::-1], axis=1)[:, ::-1].ravel()
    start = np.arange(n - width + 1)
    return np.maximum(suffix[start], prefix[start + width - 1])


def _trace(node: Formula, signal: np.ndarray, dt: float, offsets: Mapping[str, np.ndarray],
           unknown: tuple[int, float] | None = None) -> np.ndarray:
    """``rho(node, k * dt)`` for every ``k`` at which the signal covers the node's horizon.

    ``unknown = (known, fill)``: every atom reads ``fill`` from sample ``known`` on (the future of a
    prefix; ``+inf`` gives the best any continuation can do, ``-inf`` the worst), and a negation
    flips ``fill``: every other operator is monotone, so this bounds ``rho`` over all continuations."""
    if isinstance(node, (Predicate, InRegion)):
        if isinstance(node, Predicate):
            idx = [i for i, _ in node.terms]
            coef = np.array([c for _, c in node.terms])
            rho = node.bound - signal[:, idx] @ coef
        elif node.name in offsets:  # the region moved: sample k sees it shifted by offsets[k]
            shifted = signal.copy()
            shifted[:, list(node.box.dims)] -= offsets[node.name]
            rho = -node.box.value(shifted)
        else:
            rho = -node.box.value(signal)
        if unknown is not None:
            rho = np.asarray(rho, dtype=float).copy()
            rho[unknown[0]:] = unknown[1]
        return rho
    if isinstance(node, Not):
        return -_trace(node.child, signal, dt, offsets, None if unknown is None else (unknown[0], -unknown[1]))
    if isinstance(node, _NAry):
        traces = [_trace(c, signal, dt, offsets, unknown) for c in node.children]
        n = min(len(r) for r in traces)
        stacked = np.stack([r[:n] for r in traces])
        return stacked.min(axis=0) if isinstance(node, And) else stacked.max(axis=0)
    if isinstance(node, (Eventually, Always)):
        a, b = whole_steps(node.a, dt), whole_steps(node.b, dt)
        child = _trace(node.child, signal, dt, offsets, unknown)
        if isinstance(node, Eventually):
            return _sliding_max(child[a:], b - a + 1)
        return -_sliding_max(-child[a:], b - a + 1)
    if isinstance(node, Until):
        a, b = whole_steps(node.a, dt), whole_steps(node.b, dt)
        rho1, rho2 = _trace(node.left, signal, dt, offsets, unknown), _trace(node.right, signal, dt, offsets, unknown)
        n = min(len(rho1), len(rho2)) - b
        # running = min rho1 on [k, k + j]; best = max over j in [a, b] of min(rho2(k + j), running)
        running = np.full(n, np.inf)
        best = np.full(n, -np.inf)
        for j in range(b + 1):
            running = np.minimum(running, rho1[j : j + n])
            if j >= a:
                best = np.maximum(best, np.minimum(running, rho2[j : j + n]))
        return best
    raise TypeError(f"not a formula node: {node!r}")


def check_dt(dt) -> float:
    """``dt`` as a float, or a ``ValueError`` unless it is a positive number of seconds."""
    if isinstance(dt, bool) or not (isinstance(dt, (int, float, np.floating, np.integer)) and dt > 0):
        raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
    return float(dt)


def _check_signal(formula: Formula, signal, dt: float, t: float) -> np.ndarray:
    check_dt(dt)
    signal = np.asarray(signal, dtype=float)
    need_dim = formula.state_dim()
    if signal.ndim != 2 or signal.shape[1] < need_dim:
        raise ValueError(
            f"signal must have shape (steps, n) with n >= {need_dim} (one row per sample, one column "
            f"per state; the formula uses state index {need_dim - 1}), got shape {signal.shape}"
        )
    bad = ~np.isfinite(signal)
    if bad.any():
        k, i = map(int, np.argwhere(bad)[0])
        raise ValueError(f"signal has {int(bad.sum())} non-finite value(s), the first {signal[k, i]} at sample {k} "
                         f"(t = {format_number(k * dt)} s), state {i}")
    need = required_steps(formula, dt, t)
    if signal.shape[0] < need:
        raise ValueError(
            f"signal has {signal.shape[0]} steps but the formula needs {need} from t = {format_number(t)} s "
            f"(horizon {format_number(formula.horizon())} s at dt = {format_number(dt)} s)"
        )
    return signal


def check_offsets(formula: Formula, signal: np.ndarray, region_offsets) -> dict[str, np.ndarray]:
    """``region_offsets`` (``{name: shifts}``, one shift or one per sample of ``signal``) checked
    against the regions ``formula`` names, as arrays of one shift per sample."""
    if not region_offsets:
        return {}
    regions = formula.regions()
    checked = {}
    for name, offset in region_offsets.items():
        if name not in regions:
            raise ValueError(f"region_offsets names {name!r}, which the formula does not use "
                             f"(its regions: {', '.join(sorted(regions)) or 'none'})")
        offset = np.asarray(offset, dtype=float)
        dims = len(regions[name].dims)
        if offset.shape != (signal.shape[0], dims):
            raise ValueError(f"region_offsets[{name!r}] must have shape {(signal.shape[0], dims)} (one shift "
                             f"per sample and region axis), got {offset.shape}")
        checked[name] = offset
    return checked


def robustness_trace(formula: Formula, signal, dt: float, region_offsets=None) -> np.ndarray:
    """``rho(formula, k * dt)`` for ``k = 0 .. steps - required_steps(formula, dt)``."""
    signal = _check_signal(formula, signal, dt, 0.0)
    return _trace(formula, signal, float(dt), check_offsets(formula, signal, region_offsets))


def robustness(formula: Formula, signal, dt: float, t: float = 0.0, region_offsets=None) -> float:
    """The robustness ``rho(x, t, formula)`` of eqs. (stl_pred)-(stl_until).

    ``signal`` has shape ``(steps, n)``: sample ``k`` is the state at time ``k * dt``. Positive means
    satisfied. Vectorised over time with numpy: every operator is evaluated for all start times at
    once (sliding-window max/min in linear time; ``U_[a,b]`` in ``O(steps * b / dt)``).

    ``region_offsets`` makes regions move: ``{name: shifts}`` with ``shifts`` of shape
    ``(steps, len(box.dims))``, so that at sample ``k`` the predicate "in ``name``" is evaluated
    against the box translated by ``shifts[k]`` (a moving obstacle, section 4.2).
    """
    signal = _check_signal(formula, signal, dt, t)
    offsets = check_offsets(formula, signal, region_offsets)
    return float(_trace(formula, signal, float(dt), offsets)[whole_steps(t, dt)])


def robustness_bounds(formula: Formula, signal, dt: float, known: int, region_offsets=None) -> tuple[float, float]:
    """The robust satisfaction interval of a prefix (Deshmukh et al., *Robust online monitoring of
    signal temporal logic*, FMSD 2017): the least and the greatest ``rho(formula, 0)`` over every
    continuation of the first ``known`` samples of ``signal`` (the rest is not read). An upper
    bound below 0 means the prefix has already violated the spec, whatever comes next; a lower bound
    above 0, that it has already satisfied it."""
    signal = np.asarray(signal, dtype=float)
    if not 0 < known <= len(signal):
        raise ValueError(f"known must count samples of the signal (1 to {len(signal)}), got {known}")
    padded = signal.copy()
    padded[known:] = signal[known - 1]  # read by no atom: any finite value will do
    padded = _check_signal(formula, padded, dt, 0.0)
    offsets = check_offsets(formula, padded, region_offsets)
    lo, hi = (float(_trace(formula, padded, float(dt), offsets, (known, fill))[0]) for fill in (-np.inf, np.inf))
    return lo, hi


def violation_time(formula: Formula, signal, dt: float, region_offsets=None) -> float | None:
    """The first time ``k * dt`` at which the prefix up to sample ``k`` violates ``formula`` whatever
    follows (:func:`robustness_bounds`' upper bound below 0), or ``None`` if no prefix of ``signal``
    does: when a run is seen to fail, not when it became unable to succeed."""
    signal = np.asarray(signal, dtype=float)
    if robustness_bounds(formula, signal, dt, len(signal), region_offsets)[1] >= 0:
        return None
    lo, hi = 0, len(signal) - 1  # the upper bound only falls as samples become known: bisect
    while lo < hi:
        mid = (lo + hi) // 2
        if robustness_bounds(formula, signal, dt, mid + 1, region_offsets)[1] < 0:
            hi = mid
        else:
            lo = mid + 1
    return lo * float(dt)


# --------------------------------------------------------------------------------------------
# stlpy


def to_stlpy(formula: Formula, dt: float, n: int | None = None):
    """The same formula as stlpy objects (time steps of ``dt``), over signals of dimension ``n``.

    stlpy evaluates ``robustness(y, k)`` on ``y`` of shape ``(n, steps)`` (our signal transposed).
    The formula is put in negation normal form first. ``U`` maps to stlpy's own ``until``, whose
    semantics differ from eq. (stl_until) (see the module docstring).
    """
    from stlpy.STL import LinearPredicate, STLTree

    n = n or max(formula.state_dim(), len(STATE_NAMES))

    def face(row: dict[int, float], b: float, negate: bool):
        a = np.zeros(n)
        for index, coef in row.items():
            a[index] = coef
        # ours a.x <= b has rho = b - a.x; stlpy's LinearPredicate(a', b') has rho = a'.x - b'
        return LinearPredicate(a, b) if negate else LinearPredicate(-a, -b)

    def build(node: Formula):
        if isinstance(node, Predicate):
            return face(dict(node.terms), node.bound, negate=False)
        if isinstance(node, InRegion):
            faces = [face(row, b, negate=False) for row, b in node.box.halfspaces()]
            return STLTree(faces, "and", [0] * len(faces))
        if isinstance(node, Not):
            inner = node.child
            if isinstance(inner, Predicate):
                return face(dict(inner.terms), inner.bound, negate=True)
            faces = [face(row, b, negate=True) for row, b in inner.box.halfspaces()]
            return STLTree(faces, "or", [0] * len(faces))
        if isinstance(node, _NAry):
            kind = "and" if isinstance(node, And) else "or"
            return STLTree([build(c) for c in node.children], kind, [0] * len(node.children))
        if isinstance(node, Eventually):
            return build(node.child).eventually(whole_steps(node.a, dt), whole_steps(node.b, dt))
        if isinstance(node, Always):
            return build(node.child).always(whole_steps(node.a, dt), whole_steps(node.b, dt))
        if isinstance(node, Until):
            return build(node.left).until(build(node.right), whole_steps(node.a, dt), whole_steps(node.b, dt))
        raise TypeError(f"not a formula node: {node!r}")

    return build(formula.nnf())
