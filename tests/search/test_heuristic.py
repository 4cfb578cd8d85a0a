"""The cost-to-go bounds of eq. 60-79: admissible against a brute-force speed profile."""

from __future__ import annotations

import numpy as np
import pytest

from traj4d.search.heuristic import Heuristic

A = 3.2174


def fastest_time(d: float, vc: float, vmax: float, arrival_cap: float, n: int = 200_001) -> float:
    """Shortest time over ``d`` from ``vc``, arriving at no more than ``arrival_cap``:
    the integral of 1 / (pointwise speed envelope), which the fastest profile flies."""
    s = np.linspace(0.0, d, n)
    up = np.sqrt(vc * vc + 2 * A * s)
    down = np.sqrt(arrival_cap**2 + 2 * A * (d - s))
    v = np.minimum(np.minimum(up, down), vmax)
    integrate = getattr(np, "trapezoid", None) or np.trapz
    return float(integrate(1.0 / v, s))


def _heuristic(cap):
    return Heuristic(kd=0.5, kt=0.5, v_max=300.0, a_max=A, a_min=-A, goal=np.zeros(3),
                     arrival_cap=cap)


@pytest.mark.parametrize("seed", range(6))
def test_arrival_cap_bound_is_admissible_and_tight(seed):
    rng = np.random.default_rng(seed)
    cap = float(rng.uniform(40, 250))
    h = _heuristic(cap)
    for _ in range(20):
        d = float(rng.uniform(50, 20_000))
        vc = float(rng.uniform(1, 300))
        if vc > np.sqrt(cap**2 + 2 * A * d):
            # it cannot slow down to the cap within d: at least the deceleration time
            assert h.time_to_go(np.array([d]), np.array([vc]))[0] <= (vc - cap) / A + 1e-9
            continue
        exact = fastest_time(d, vc, 300.0, cap)
        got = float(h.time_to_go(np.array([d]), np.array([vc]))[0])
        assert got <= exact * (1 + 1e-6)
        assert got == pytest.approx(exact, rel=2e-3)


def test_arrival_cap_only_tightens_the_free_bound():
    d = np.linspace(10, 20_000, 400)
    vc = np.linspace(0, 300, 400)
    free = _heuristic(None).time_to_go(d, vc)
    capped = _heuristic(100.0).time_to_go(d, vc)
    assert np.all(capped >= free - 1e-9)
    assert np.any(capped > free + 1.0)
    assert np.array_equal(_heuristic(300.0).time_to_go(d, vc), free)  # a cap at v_max: no change
