"""Safe arithmetic expressions for scenario fields.

An expression string (docs/scenario-format.md, "Expressions") is parsed with
:mod:`ast` into a small tree, checked against a whitelist, and never passed to
``eval``. The tree can then be evaluated three ways:

* :meth:`Expression.evaluate` with numpy arrays (vectorized, used by the search
  and the verifier);
* :meth:`Expression.bounds` with intervals: a guaranteed enclosure of the value
  over boxes of the variables (interval arithmetic), which is what makes the
  moving-obstacle checks conservative and bounds speed fields for the heuristic;
* :meth:`Expression.to_casadi` with CasADi symbols, for the smoothing stage.
"""

from __future__ import annotations

import ast
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import ExpressionError

FUNCTIONS_1 = ("abs", "sqrt", "sin", "cos", "tan", "exp")
FUNCTIONS_N = ("min", "max")
MAX_LENGTH = 2000
MAX_NODES = 500

_BINARY = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}

# A node is a tuple: ("num", value) | ("var", name) | ("neg", a)
#                    | (op, a, b) with op in + - * / ** | ("call", fname, (args...))
Node = tuple


def parse_expression(
    text: str, variables: tuple[str, ...], constants: Mapping[str, float] | None = None
) -> Expression:
    """Parse ``text`` into an :class:`Expression` over ``variables``.

    ``constants`` maps extra names (``pi``, ``g``) to numbers; ``pi`` is always
    known. Raises :class:`ExpressionError` naming the rule broken.
    """
    if not isinstance(text, str):
        raise ExpressionError(f"expression must be a string, got {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"expression longer than {MAX_LENGTH} characters")
    if not text.strip():
        raise ExpressionError("expression is empty")
    known = {"pi": math.pi, **(dict(constants) if constants else {})}
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError) as exc:
        msg = getattr(exc, "msg", None) or "not a valid expression"
        raise ExpressionError(f"cannot parse expression {text!r}: {msg}") from None
    counter = [0]
    try:
        node = _convert(tree.body, frozenset(variables), known, counter)
    except RecursionError:
        raise ExpressionError(f"expression {text!r} is nested too deeply") from None
    used = tuple(sorted(_variables_of(node)))
    return Expression(source=text.strip(), node=node, variables=used)


def _convert(n: ast.AST, variables: frozenset[str], known: dict, counter: list) -> Node:
    counter[0] += 1
    if counter[0] > MAX_NODES:
        raise ExpressionError(f"expression has more than {MAX_NODES} terms")
    if isinstance(n, ast.Constant):
        if isinstance(n.value, bool) or not isinstance(n.value, int | float):
            raise ExpressionError(f"{n.value!r} is not a number")
        value = float(n.value)
        if not math.isfinite(value):
            raise ExpressionError(f"{n.value!r} is not a finite number")
        return ("num", value)
    if isinstance(n, ast.Name):
        if n.id in variables:
            return ("var", n.id)
        if n.id in known:
            return ("num", float(known[n.id]))
        allowed = ", ".join(sorted(variables | set(known)))
        raise ExpressionError(f"unknown name {n.id!r} (allowed: {allowed})")
    if isinstance(n, ast.UnaryOp) and isinstance(n.op, ast.USub | ast.UAdd):
        inner = _convert(n.operand, variables, known, counter)
        if not isinstance(n.op, ast.USub):
            return inner
        # a negative number is a number (so 2**-1 is an integer power)
        return ("num", -inner[1]) if inner[0] == "num" else ("neg", inner)
    if isinstance(n, ast.BinOp) and type(n.op) in _BINARY:
        return (
            _BINARY[type(n.op)],
            _convert(n.left, variables, known, counter),
            _convert(n.right, variables, known, counter),
        )
    if isinstance(n, ast.Call):
        if not isinstance(n.func, ast.Name):
            raise ExpressionError("only plain function names may be called")
        name = n.func.id
        if n.keywords:
            raise ExpressionError(f"{name}() takes no keyword arguments")
        if name in FUNCTIONS_1:
            if len(n.args) != 1:
                raise ExpressionError(f"{name}() takes exactly one argument")
        elif name in FUNCTIONS_N:
            if len(n.args) < 2:
                raise ExpressionError(f"{name}() takes at least two arguments")
        else:
            allowed = ", ".join(FUNCTIONS_1 + FUNCTIONS_N)
            raise ExpressionError(f"unknown function {name!r} (allowed: {allowed})")
        args = tuple(_convert(a, variables, known, counter) for a in n.args)
        return ("call", name, args)
    raise ExpressionError(
        f"{type(n).__name__} is not allowed (numbers, names, + - * / **, parentheses"
        " and whitelisted functions only)"
    )


def _variables_of(node: Node) -> set[str]:
    kind = node[0]
    if kind == "num":
        return set()
    if kind == "var":
        return {node[1]}
    if kind == "neg":
        return _variables_of(node[1])
    if kind == "call":
        out: set[str] = set()
        for a in node[2]:
            out |= _variables_of(a)
        return out
    return _variables_of(node[1]) | _variables_of(node[2])


@dataclass(frozen=True, slots=True)
class Expression:
    """A parsed, whitelisted expression. Immutable and hashable by source."""

    source: str
    node: Node = field(repr=False, compare=False)
    variables: tuple[str, ...] = ()

    @property
    def is_constant(self) -> bool:
        return not self.variables

    def scaled(self, factor: float) -> Expression:
        """This expression times ``factor`` (e.g. degrees to radians)."""
        return Expression(
            source=f"({self.source}) * {factor!r}",
            node=("*", self.node, ("num", float(factor))),
            variables=self.variables,
        )

    # -- numpy --------------------------------------------------------------
    def evaluate(self, **values: Any) -> np.ndarray:
        """Value for numpy array arguments (broadcast together), as float64."""
        with np.errstate(all="ignore"):
            out = _eval_np(self.node, values)
        shape = np.broadcast_shapes(*(np.shape(v) for v in values.values())) if values else ()
        return np.broadcast_to(np.asarray(out, dtype=float), shape).copy()

    # -- intervals ----------------------------------------------------------
    def bounds(self, **boxes: tuple[Any, Any]) -> tuple[np.ndarray, np.ndarray]:
        """Guaranteed (lo, hi) of the value for each variable in [lo, hi].

        Elementwise over numpy arrays. Where no finite bound can be proven
        (division by an interval holding 0, tan across a pole, overflow) the
        bound is infinite, which callers treat as "could be anything".
        """
        iv = {k: (np.asarray(v[0], float), np.asarray(v[1], float)) for k, v in boxes.items()}
        with np.errstate(all="ignore"):
            lo, hi = _eval_iv(self.node, iv)
        lo = np.where(np.isnan(lo), -np.inf, lo)
        hi = np.where(np.isnan(hi), np.inf, hi)
        return np.asarray(lo, float), np.asarray(hi, float)

    def unproven_finite(self, name: str, lo: float, hi: float, *, cells: int = 64,
                        depth: int = 40, max_cells: int = 4096) -> tuple[float, str] | None:
        """Prove the value finite and defined for every ``name`` in ``[lo, hi]``.

        Interval bounds over ``cells`` equal pieces; a piece whose bound is infinite
        (a pole, an overflow, or just a loose bound) or that may leave a function's
        domain is halved, up to ``depth`` times. Returns ``None`` when every piece is
        proven, else ``(t, why)``: the first piece still unproven (its midpoint) and
        ``"pole"`` or ``"domain"``. More than ``max_cells`` unproven pieces at one
        level also fail: the bounds are not converging. Fixed depth, so the cost is
        bounded and the answer deterministic; a finite expression whose interval
        bounds stay loose where it is finite can be refused (never the reverse).
        """
        others = [v for v in self.variables if v != name]
        if others:
            raise ValueError(f"expression depends on {', '.join(others)}, not only {name}")
        frac = np.arange(cells + 1) / cells
        edges = lo + (hi - lo) * frac
        edges[-1] = hi
        a, b = edges[:-1], edges[1:]
        for level in range(depth + 1):
            undefined: list = []
            with np.errstate(all="ignore"):
                blo, bhi = _eval_iv(self.node, {name: (a, b)}, undefined)
            domain = np.zeros(a.shape, bool)
            for mask in undefined:
                domain |= np.broadcast_to(mask, a.shape)
            ok = np.broadcast_to(np.isfinite(blo) & np.isfinite(bhi), a.shape) & ~domain
            if ok.all():
                return None
            a, b, domain = a[~ok], b[~ok], domain[~ok]
            if level == depth or a.size > max_cells:
                k = int(np.argmin(a))
                return float(0.5 * (a[k] + b[k])), "domain" if domain[k] else "pole"
            m = 0.5 * (a + b)
            a, b = np.concatenate([a, m]), np.concatenate([m, b])
        return None  # pragma: no cover (the loop returns at level == depth)

    # -- structure ----------------------------------------------------------
    def affine_in(self, name: str) -> tuple[float, float] | None:
        """``(a, b)`` with the expression equal to ``a + b * name`` for every value of
        ``name``, read from its tree (sums, differences, products and quotients by
        constants); ``None`` when the tree is not of that form, or depends on another
        variable. A tree that is affine only after simplification (``t * t / t``)
        gives ``None``: never a false claim."""
        if any(v != name for v in self.variables):
            return None
        return _affine(self.node, name)

    # -- CasADi -------------------------------------------------------------
    def to_casadi(self, **symbols: Any) -> Any:
        """The expression built from CasADi symbols (SX/MX) or numbers."""
        import casadi as ca

        return _eval_ca(self.node, symbols, ca)


def _affine(node: Node, name: str) -> tuple[float, float] | None:
    """``(a, b)`` of a tree equal to ``a + b * name``, else None (see ``affine_in``)."""
    if name not in _variables_of(node):
        with np.errstate(all="ignore"):
            value = float(np.asarray(_eval_np(node, {}), float))
        return (value, 0.0) if math.isfinite(value) else None
    kind = node[0]
    if kind == "var":
        return (0.0, 1.0)
    if kind == "neg":
        inner = _affine(node[1], name)
        return None if inner is None else (-inner[0], -inner[1])
    if kind not in ("+", "-", "*", "/"):
        return None  # a function or a power of the variable
    left, right = _affine(node[1], name), _affine(node[2], name)
    if left is None or right is None:
        return None
    (a0, b0), (a1, b1) = left, right
    if kind == "+":
        out = (a0 + a1, b0 + b1)
    elif kind == "-":
        out = (a0 - a1, b0 - b1)
    elif kind == "*":
        if b0 != 0.0 and b1 != 0.0:
            return None  # a square
        out = (a0 * a1, b0 * a1 + a0 * b1)
    else:
        if b1 != 0.0 or a1 == 0.0:
            return None  # divided by the variable, or by zero
        out = (a0 / a1, b0 / a1)
    return out if all(math.isfinite(c) for c in out) else None


def _eval_np(node: Node, v: Mapping[str, Any]) -> Any:
    kind = node[0]
    if kind == "num":
        return node[1]
    if kind == "var":
        return np.asarray(v[node[1]], dtype=float)
    if kind == "neg":
        return -_eval_np(node[1], v)
    if kind == "call":
        args = [_eval_np(a, v) for a in node[2]]
        name = node[1]
        if name == "min":
            return _reduce(np.minimum, args)
        if name == "max":
            return _reduce(np.maximum, args)
        return _NP_FUNCS[name](args[0])
    a = _eval_np(node[1], v)
    b = _eval_np(node[2], v)
    if kind == "+":
        return np.add(a, b)
    if kind == "-":
        return np.subtract(a, b)
    if kind == "*":
        return np.multiply(a, b)
    if kind == "/":
        return np.divide(a, b)
    return np.power(np.asarray(a, float), b)


_NP_FUNCS = {
    "abs": np.abs,
    "sqrt": np.sqrt,
    "sin": np.sin,
    "cos": np.cos,
    "tan": np.tan,
    "exp": np.exp,
}


def _reduce(f, args):
    out = args[0]
    for a in args[1:]:
        out = f(out, a)
    return out


def _eval_ca(node: Node, v: Mapping[str, Any], ca: Any) -> Any:
    kind = node[0]
    if kind == "num":
        return node[1]
    if kind == "var":
        return v[node[1]]
    if kind == "neg":
        return -_eval_ca(node[1], v, ca)
    if kind == "call":
        args = [_eval_ca(a, v, ca) for a in node[2]]
        name = node[1]
        if name == "min":
            return _reduce(ca.fmin, args)
        if name == "max":
            return _reduce(ca.fmax, args)
        return {
            "abs": ca.fabs,
            "sqrt": ca.sqrt,
            "sin": ca.sin,
            "cos": ca.cos,
            "tan": ca.tan,
            "exp": ca.exp,
        }[name](args[0])
    a = _eval_ca(node[1], v, ca)
    b = _eval_ca(node[2], v, ca)
    if kind == "+":
        return a + b
    if kind == "-":
        return a - b
    if kind == "*":
        return a * b
    if kind == "/":
        return a / b
    return a**b


# -- interval arithmetic ----------------------------------------------------
_INF = np.inf


def _eval_iv(node: Node, v: Mapping[str, tuple], undefined: list | None = None
             ) -> tuple[np.ndarray, np.ndarray]:
    """Interval enclosure of ``node``. When ``undefined`` is a list, a mask is appended
    to it for every argument that may leave its function's domain (sqrt of a
    negative, a fractional power of a negative or zero base), which the enclosure
    itself does not show (it bounds the defined values only)."""
    kind = node[0]
    if kind == "num":
        c = np.asarray(node[1], float)
        return c, c
    if kind == "var":
        return v[node[1]]
    if kind == "neg":
        lo, hi = _eval_iv(node[1], v, undefined)
        return -hi, -lo
    if kind == "call":
        args = [_eval_iv(a, v, undefined) for a in node[2]]
        name = node[1]
        if name == "sqrt" and undefined is not None:
            undefined.append(np.asarray(args[0][0]) < 0)
        if name == "min":
            return _reduce(np.minimum, [a[0] for a in args]), _reduce(
                np.minimum, [a[1] for a in args]
            )
        if name == "max":
            return _reduce(np.maximum, [a[0] for a in args]), _reduce(
                np.maximum, [a[1] for a in args]
            )
        return _IV_FUNCS[name](*args[0])
    a = _eval_iv(node[1], v, undefined)
    b = _eval_iv(node[2], v, undefined)
    if kind == "**" and undefined is not None and not _integer_exponent(node[2]):
        positive_power = node[2][0] == "num" and node[2][1] > 0
        lo_a = np.asarray(a[0])
        undefined.append(lo_a < 0 if positive_power else lo_a <= 0)
    if kind == "+":
        return a[0] + b[0], a[1] + b[1]
    if kind == "-":
        return a[0] - b[1], a[1] - b[0]
    if kind == "*":
        return _iv_mul(a, b)
    if kind == "/":
        return _iv_div(a, b)
    return _iv_pow(a, b, node[2])


def _integer_exponent(node: Node) -> bool:
    return node[0] == "num" and float(node[1]).is_integer()


def _iv_mul(a, b):
    p = np.stack(np.broadcast_arrays(a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1]))
    p = np.where(np.isnan(p), 0.0, p)  # 0 * inf: the factor that is exactly 0 wins
    return p.min(axis=0), p.max(axis=0)


def _iv_div(a, b):
    lo_b, hi_b = np.broadcast_arrays(b[0], b[1])
    straddles = (lo_b <= 0) & (hi_b >= 0)
    safe_lo = np.where(straddles, 1.0, lo_b)
    safe_hi = np.where(straddles, 1.0, hi_b)
    lo, hi = _iv_mul(a, (1.0 / safe_hi, 1.0 / safe_lo))
    return np.where(straddles, -_INF, lo), np.where(straddles, _INF, hi)


def _iv_pow(a, b, exponent_node):
    lo_a, hi_a = np.broadcast_arrays(*a)
    if exponent_node[0] == "num" and float(exponent_node[1]).is_integer():
        n = int(exponent_node[1])
        if n == 0:
            one = np.ones_like(lo_a)
            return one, one
        if n > 0:
            p_lo, p_hi = lo_a**n, hi_a**n
            if n % 2 == 1:
                return p_lo, p_hi
            mn = np.where((lo_a <= 0) & (hi_a >= 0), 0.0, np.minimum(p_lo, p_hi))
            return mn, np.maximum(p_lo, p_hi)
        # negative integer power: x**n = 1 / x**(-n)
        inner = _iv_pow(a, b, ("num", float(-n)))
        return _iv_div((np.ones_like(lo_a), np.ones_like(lo_a)), inner)
    if exponent_node[0] == "num" and exponent_node[1] > 0:
        # x**e for a constant e > 0 grows with x >= 0 (0**e = 0); a negative base has none
        e = float(exponent_node[1])
        ok = lo_a >= 0
        return (np.where(ok, np.maximum(lo_a, 0.0) ** e, -_INF),
                np.where(ok, np.maximum(hi_a, 0.0) ** e, _INF))
    # general power: only proven for a positive base, via exp(b * log(a))
    positive = lo_a > 0
    log_lo = np.log(np.where(positive, lo_a, 1.0))
    log_hi = np.log(np.where(positive, hi_a, 1.0))
    e_lo, e_hi = _iv_mul((log_lo, log_hi), b)
    lo, hi = np.exp(e_lo), np.exp(e_hi)
    return np.where(positive, lo, -_INF), np.where(positive, hi, _INF)


def _iv_abs(lo, hi):
    mag_lo = np.where(lo >= 0, lo, np.where(hi <= 0, -hi, 0.0))
    return mag_lo, np.maximum(np.abs(lo), np.abs(hi))


def _iv_sqrt(lo, hi):
    return np.sqrt(np.maximum(lo, 0.0)), np.sqrt(np.maximum(hi, 0.0))


def _iv_exp(lo, hi):
    return np.exp(lo), np.exp(hi)


def _contains_point(lo, hi, offset, period):
    """Whether [lo, hi] holds some offset + k * period."""
    return np.floor((hi - offset) / period) >= np.ceil((lo - offset) / period)


def _iv_sin(lo, hi):
    lo, hi = np.broadcast_arrays(lo, hi)
    two_pi = 2 * math.pi
    s_lo, s_hi = np.sin(lo), np.sin(hi)
    top = np.where(_contains_point(lo, hi, math.pi / 2, two_pi), 1.0, np.maximum(s_lo, s_hi))
    bottom = np.where(_contains_point(lo, hi, -math.pi / 2, two_pi), -1.0, np.minimum(s_lo, s_hi))
    wide = ~np.isfinite(lo) | ~np.isfinite(hi) | (hi - lo >= two_pi)
    return np.where(wide, -1.0, bottom), np.where(wide, 1.0, top)


def _iv_cos(lo, hi):
    return _iv_sin(lo + math.pi / 2, hi + math.pi / 2)


def _iv_tan(lo, hi):
    lo, hi = np.broadcast_arrays(lo, hi)
    pole = _contains_point(lo, hi, math.pi / 2, math.pi) | ~np.isfinite(lo) | ~np.isfinite(hi)
    return np.where(pole, -_INF, np.tan(lo)), np.where(pole, _INF, np.tan(hi))


_IV_FUNCS = {
    "abs": _iv_abs,
    "sqrt": _iv_sqrt,
    "sin": _iv_sin,
    "cos": _iv_cos,
    "tan": _iv_tan,
    "exp": _iv_exp,
}
