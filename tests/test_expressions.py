"""The safe expression parser: whitelist, numpy values, interval bounds, CasADi form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from traj4d.errors import ExpressionError
from traj4d.expressions import parse_expression

VARS = ("x", "y", "h")


def test_paper_speed_field_values():
    e = parse_expression("100 + 200 * abs(2 * y / 2500)", VARS)
    assert e.variables == ("y",)
    np.testing.assert_allclose(e.evaluate(x=0, y=np.array([0.0, 625, -1250]), h=0), [100, 200, 300])


@pytest.mark.parametrize(
    "text, rule",
    [
        ("__import__('os').system('true')", "only plain function names"),
        ("__import__('os')", "unknown function"),
        ("x.real", "Attribute is not allowed"),
        ("open", "unknown name"),
        ("z + 1", "unknown name 'z'"),
        ("1 if x else 2", "IfExp is not allowed"),
        ("[x]", "List is not allowed"),
        ("'a'", "is not a number"),
        ("x < 2", "Compare is not allowed"),
        ("min(x)", "at least two"),
        ("sqrt(x, y)", "exactly one"),
        ("lambda: 1", "Lambda is not allowed"),
        ("x +", "cannot parse"),
        ("", "empty"),
        ("sin(x=1)", "keyword"),
        ("(" * 300 + "1" + ")" * 300, "nested too deeply|more than|cannot parse"),
    ],
)
def test_whitelist_refuses(text, rule):
    with pytest.raises(ExpressionError, match=rule):
        parse_expression(text, VARS)


def test_constants_pi_and_g():
    e = parse_expression("g * pi", ("t",), {"g": 32.174})
    assert float(e.evaluate()) == pytest.approx(32.174 * math.pi)


SOUNDNESS = [
    "x * y - 3",
    "x / (y + 10)",
    "abs(x) ** 2 + sqrt(abs(y))",
    "sin(x) * cos(y) + tan(x / 10)",
    "exp(x / 5) - min(x, y) + max(x, -y, 2)",
    "x ** 3 - y ** -2",
    "(x - y) ** 0.5",
    "-x * -y / 2",
]


@pytest.mark.parametrize("text", SOUNDNESS)
def test_interval_bounds_enclose_sampled_values(text):
    e = parse_expression(text, ("x", "y"))
    rng = np.random.default_rng(7)
    for _ in range(200):
        a, b = np.sort(rng.uniform(-8, 8, 2))
        c, d = np.sort(rng.uniform(-8, 8, 2))
        lo, hi = e.bounds(x=(a, b), y=(c, d))
        xs = rng.uniform(a, b, 400)
        ys = rng.uniform(c, d, 400)
        vals = e.evaluate(x=xs, y=ys)
        vals = vals[np.isfinite(vals)]
        if vals.size:
            assert lo <= vals.min() + 1e-9 and vals.max() - 1e-9 <= hi


def test_bounds_are_tight_for_monotone_expressions():
    e = parse_expression("-1000 + 10 * t", ("t",))
    lo, hi = e.bounds(t=(np.array([0.0, 5.0]), np.array([1.0, 10.0])))
    np.testing.assert_allclose(lo, [-1000, -950])
    np.testing.assert_allclose(hi, [-990, -900])


def test_casadi_form_matches_numpy():
    casadi = pytest.importorskip("casadi")
    e = parse_expression("100 + 200 * abs(2 * y / 2500) + sin(x) * max(h, 3)", VARS)
    x, y, h = (casadi.SX.sym(n) for n in VARS)
    f = casadi.Function("f", [x, y, h], [e.to_casadi(x=x, y=y, h=h)])
    for px, py, ph in [(0.1, -300.0, 2.0), (1.0, 1200.0, 10.0)]:
        assert float(f(px, py, ph)) == pytest.approx(float(e.evaluate(x=px, y=py, h=ph)))


# -- proving finiteness over an interval (issue 10 item 8) ------------------------------
@pytest.mark.parametrize(
    "text, horizon, near, why",
    [
        ("1/(t - 0.37)", 200, 0.37, "pole"),  # between every sample of a 200 s horizon
        ("(t - 0.37)**-2", 10, 0.37, "pole"),
        ("5 + 1/(sin(t) - 0.5)", 100, math.asin(0.5), "pole"),
        ("tan(t)", 200, math.pi / 2, "pole"),
        ("exp(t)", 710, math.log(np.finfo(float).max), "pole"),  # overflow
        ("sqrt(abs(t - 0.37) - 1e-6)", 200, 0.37, "domain"),  # sqrt of a negative, briefly
        ("(t - 3)**0.5", 10, 0.0, "domain"),
    ],
)
def test_unproven_finite_finds_poles_between_samples(text, horizon, near, why):
    e = parse_expression(text, ("t",))
    got = e.unproven_finite("t", 0.0, float(horizon))
    assert got is not None
    assert got[1] == why
    assert got[0] == pytest.approx(near, abs=1e-3)


@pytest.mark.parametrize(
    "text, horizon",
    [
        ("1/(t + 1)", 200),
        ("sqrt(t)", 200),
        ("t**0.5 + 1/(t + 1)**0.5", 200),
        ("-1000 + 10*t", 200),
        ("100*sin(t/10)", 200),
        ("tan(t/1000)", 200),
        ("1/(2 + sin(t))", 10_000),
        ("1/(t - 0.37)", 0.3),  # the pole lies beyond the horizon
        ("exp(t)", 700),
        ("max(1/(t + 1), 2) * cos(t)", 200),
    ],
)
def test_unproven_finite_accepts_finite_expressions(text, horizon):
    assert parse_expression(text, ("t",)).unproven_finite("t", 0.0, float(horizon)) is None


def test_unproven_finite_is_for_one_variable():
    with pytest.raises(ValueError, match="depends on x"):
        parse_expression("x + t", ("x", "t")).unproven_finite("t", 0.0, 1.0)


def test_negative_numbers_are_numbers():
    # -2 is a number, so x**-2 is an integer power (defined for negative x)
    e = parse_expression("x**-2", VARS)
    assert e.node == ("**", ("var", "x"), ("num", -2.0))
    lo, hi = e.bounds(x=(-2.0, -1.0))
    assert (float(lo), float(hi)) == (0.25, 1.0)
    assert float(parse_expression("-3 - -x", VARS).evaluate(x=1.0)) == -2.0


def test_fractional_power_of_a_base_from_zero_is_bounded():
    # x**0.5 on [0, 4] is [0, 2]; the log route gave no bound for a base touching 0
    lo, hi = parse_expression("x**0.5", VARS).bounds(x=(0.0, 4.0))
    assert (float(lo), float(hi)) == (0.0, 2.0)
    lo, hi = parse_expression("x**0.5", VARS).bounds(x=(-1.0, 4.0))
    assert (float(lo), float(hi)) == (-math.inf, math.inf)


@pytest.mark.parametrize("text, coefficients", [
    ("-1000 + 10*t", (-1000.0, 10.0)),
    ("3", (3.0, 0.0)),
    ("2 * (t - 4) / 5", (-1.6, 0.4)),
    ("-(t * 3) + pi", (math.pi, -3.0)),
    ("2 ** 3 * t", (0.0, 8.0)),
    ("t * 0 + 1", (1.0, 0.0)),
])
def test_affine_expressions_give_their_coefficients(text, coefficients):
    e = parse_expression(text, ("t",))
    a, b = e.affine_in("t")
    assert (a, b) == pytest.approx(coefficients)
    t = np.linspace(-50.0, 50.0, 11)
    np.testing.assert_allclose(e.evaluate(t=t), a + b * t, rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("text", ["t * t", "t / t", "t ** 1", "sin(t)", "abs(t)",
                                  "1 / t", "min(t, 3)", "t / 0", "x + t"])
def test_expressions_not_affine_by_their_tree_say_so(text):
    e = parse_expression(text, ("t", "x"))
    assert e.affine_in("t") is None


def test_affine_time_functions_are_bounded_by_their_ends():
    from traj4d.geometry.motion import TimeExpression

    f = TimeExpression(parse_expression("-1000 + 10 * t", ("t",)))
    assert f.affine
    t0, t1 = np.array([0.0, 5.0, 7.0]), np.array([10.0, 2.0, 7.0])  # either order
    lo, hi = f.bounds(t0, t1)
    np.testing.assert_array_equal(lo, [-1000.0, -980.0, -930.0])
    np.testing.assert_array_equal(hi, [-900.0, -950.0, -930.0])
    curved = TimeExpression(parse_expression("t * t", ("t",)))
    assert not curved.affine
    lo, hi = curved.bounds(np.array([-1.0]), np.array([2.0]))
    assert lo[0] <= 0.0 and hi[0] >= 4.0
