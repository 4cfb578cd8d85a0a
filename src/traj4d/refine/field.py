"""The speed-field surrogate: a field's kinks rounded off on the safe side.

The NLP imposes a speed field's limits at every output sample; CasADi's exact
``fabs``/``fmin``/``fmax`` stall IPOPT on a kink, so :class:`FieldSmoother`
replaces each kink whose effect has a known sign by a smooth bound on the
conservative side.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

from ..expressions import Expression


def _is_constant_node(node: tuple) -> bool:
    """Whether an expression subtree has no variable (its sign is then known)."""
    kind = node[0]
    if kind == "num":
        return True
    if kind == "var":
        return False
    if kind == "neg":
        return _is_constant_node(node[1])
    if kind == "call":
        return all(_is_constant_node(a) for a in node[2])
    return _is_constant_node(node[1]) and _is_constant_node(node[2])


def _constant_value(node: tuple) -> float:
    """The value of a subtree without variables."""
    return float(Expression(source="", node=node).evaluate())


class FieldSmoother:
    """A speed field as a CasADi expression with its kinks rounded off *soundly*.

    ``abs``, ``min`` and ``max`` (``min(a, b) = (a + b) / 2 - |a - b| / 2``) have a
    kink where their argument vanishes; CasADi's ``fabs`` has derivative 0 there, and
    a path lying on the kink (e.g. on ``y = 0`` of ``100 + 200 |2 y / D|``) stalls
    IPOPT. Each kink whose effect on the field has a known sign (it sits below
    only ``+``, ``-``, multiplication or division by constants, ``sqrt``, ``exp``,
    ``min`` and ``max``, all monotone) is replaced by a smooth function on the
    *conservative* side: for an upper limit (``v <= v_max``) a surrogate below the
    field, ``|u| >= sqrt(u^2 + e^2) - e`` (``shape="shift"``, error at most ``e``)
    or ``|u| >= u^2 / sqrt(u^2 + e^2)`` (``shape="ratio"``, error at most ``0.3 e``,
    vanishing away from the kink), and for a lower limit one above it,
    ``|u| <= sqrt(u^2 + e^2)``. Every other kink keeps the exact ``fabs``/``fmin``/
    ``fmax``. ``e`` is ``rel`` times the largest ``|u|`` over ``box`` (interval
    bounds), or over the sample points ``points`` when that is unbounded.
    """

    def __init__(self, rel: float, box: tuple[np.ndarray, np.ndarray],
                 points: np.ndarray, shape: str = "shift") -> None:
        self.rel = float(rel)
        self.box = box
        self.points = np.asarray(points, float)
        self.shape = shape

    def to_casadi(self, expr: Expression, world: list[Any], side: int) -> Any:
        """``expr`` at CasADi ``world = [x, y, h]``; ``side`` +1: the result must stay
        <= the field, -1: >= the field, 0: exact."""
        return self._eval(expr.node, {"x": world[0], "y": world[1], "h": world[2]},
                          side if self.rel > 0 else 0)

    def _width(self, node: tuple) -> float | None:
        e = Expression(source="", node=node)
        lo, hi = self.box
        b_lo, b_hi = e.bounds(x=(lo[0], hi[0]), y=(lo[1], hi[1]), h=(lo[2], hi[2]))
        m = float(max(abs(float(b_lo)), abs(float(b_hi))))
        if not math.isfinite(m):
            p = self.points
            vals = e.evaluate(x=p[:, 0], y=p[:, 1], h=p[:, 2])
            m = float(np.max(np.abs(vals))) if vals.size else 0.0
        if not (math.isfinite(m) and m > 0):
            return None
        return self.rel * m

    def _eval(self, node: tuple, v: dict, side: int) -> Any:
        if side == 0:  # no side to keep: the expression's own exact CasADi form
            return Expression(source="", node=node).to_casadi(**v)
        kind = node[0]
        if kind == "num":
            return node[1]
        if kind == "var":
            return v[node[1]]
        if kind == "neg":
            return -self._eval(node[1], v, -side)
        if kind == "call":
            name, args = node[1], node[2]
            if name in ("min", "max"):
                if len(args) < 2:
                    return self._eval(args[0], v, side)
                # (a + b) / 2 -+ |(a - b) / 2|, pairwise; monotone in both arguments
                acc = args[0]
                for b in args[1:]:
                    half = ("/", ("-", acc, b), ("num", 2.0))
                    mean = ("/", ("+", acc, b), ("num", 2.0))
                    dev = ("call", "abs", (half,))
                    acc = ("-", mean, dev) if name == "min" else ("+", mean, dev)
                return self._eval(acc, v, side)
            if name == "abs":
                return self._smooth_abs(args[0], v, side)
            inner_side = side if name in ("sqrt", "exp") else 0
            a = self._eval(args[0], v, inner_side)
            return {"sqrt": ca.sqrt, "sin": ca.sin, "cos": ca.cos, "tan": ca.tan,
                    "exp": ca.exp}[name](a)
        left, right = node[1], node[2]
        if kind in ("+", "-"):
            a = self._eval(left, v, side)
            b = self._eval(right, v, side if kind == "+" else -side)
            return a + b if kind == "+" else a - b
        if kind in ("*", "/"):
            sa = sb = 0
            if _is_constant_node(right):
                c = _constant_value(right)
                sa = side * (1 if c > 0 else -1 if c < 0 else 0)
            elif kind == "*" and _is_constant_node(left):
                c = _constant_value(left)
                sb = side * (1 if c > 0 else -1 if c < 0 else 0)
            a = self._eval(left, v, sa)
            b = self._eval(right, v, sb)
            return a * b if kind == "*" else a / b
        return self._eval(left, v, 0) ** self._eval(right, v, 0)

    def _smooth_abs(self, arg: tuple, v: dict, side: int) -> Any:
        e = self._width(arg)
        # |u| is increasing in u for u > 0 and decreasing for u < 0: the argument's
        # own kinks cannot be given a side, so they stay exact
        u = self._eval(arg, v, 0)
        if e is None:
            return ca.fabs(u)
        r = ca.sqrt(u * u + e * e)
        if side < 0:
            return r
        return r - e if self.shape == "shift" else u * u / r
