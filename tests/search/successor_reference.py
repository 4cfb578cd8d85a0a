"""The successor rule of eq. 36-53 for one state, written a second way: numpy over
all offsets and increments at once, where ``successors.py`` loops in compiled
code. Tests hold the two to the same successors, bit for bit.

It reads the generator's tables (offsets, turn windows, static move status,
speed fields) but none of its enumeration.
"""

from __future__ import annotations

import math

import numpy as np

TOL = 1e-9


def reference_successors(gen, cell: int, l: int, vc: float, came: int, t_s: float) -> dict:
    """Arrays offset, target, l, v, step_time of one state's successors, in the order
    of its turn window's offsets, each offset's increments ascending, the step into
    the goal (with a goal speed) last."""
    sp = gen.space
    off = gen.window(came)
    off = off[gen.static_ok(np.full(off.size, cell, dtype=np.int64), off)]
    target = cell + gen.cell_step[off]
    dd, dh = gen.length[off], gen.dh_abs[off]
    keep = np.ones(off.size, bool)
    limit = np.full(off.size, gen.max_heading_change)
    if vc > 0:
        keep &= dh * vc <= gen.climb_rate_max * dd * (1 + TOL)  # eq. 39
        limit = np.minimum(limit, (gen.yaw_rate_max / vc) * dd)  # eq. 43
    if came >= 0:
        turn = np.abs((gen.heading[off] - gen.heading[came] + math.pi) % (2 * math.pi) - math.pi)
        keep &= turn <= limit * (1 + TOL) + TOL
    off, target, dd, dh = off[keep], target[keep], dd[keep], dh[keep]
    vmin = np.full(off.size, gen.vmin_const) if gen.vmin_at is None else gen.vmin_at[target]
    vmax = np.full(off.size, gen.vmax_const) if gen.vmax_at is None else gen.vmax_at[target]
    into = (target == gen.goal_cell) if gen.goal_speed is not None else np.zeros(off.size, bool)
    dt, amax, amin, vc2 = sp.dt, gen.a_max, gen.a_min, vc * vc
    rows = []
    with np.errstate(divide="ignore", invalid="ignore"):
        v_acc = np.sqrt(vc2 + (2 * amax) * dd)
        d_t1 = (vmax * vmax - vc2) / (2 * amax)
        tau_min = np.where(dd <= d_t1, (v_acc - vc) / amax,
                           (vmax - vc) / amax + (dd - d_t1) / vmax)  # eq. 48-49
        v_dec = np.sqrt(np.maximum(vc2 + (2 * amin) * dd, 0.0))
        d_t2 = (vmin * vmin - vc2) / (2 * amin)
        tau_max = np.where(dd <= d_t2, (v_dec - vc) / amin,
                           (vmin - vc) / amin + (dd - d_t2) / vmin)  # eq. 50-51
        m_lo = np.maximum(1.0, np.ceil(tau_min / dt - TOL))
        m_hi = np.minimum(np.floor(np.minimum(tau_max, sp.horizon - l * dt) / dt + TOL),
                          sp.nt - l)
        two_d = 2 * dd
        v_up = np.minimum(v_acc * (1 + TOL) + TOL,
                          two_d * gen.climb_rate_max / dh * (1 + TOL) + TOL - vc)
        v_low = np.maximum(v_dec, two_d / (sp.horizon - t_s) - vc) * (1 - TOL) - TOL
        if vc <= 0:
            v_low = np.maximum(v_low, 1e-12)
        # the three runs of m (eq. 52-53): the first increment when it clips to v_max,
        # the unclipped ones within the speed bounds, the first that clips to v_min
        step_dt = two_d / dt
        m_he = np.ceil(step_dt / (vmax + vc) - TOL)
        m_le = np.floor(step_dt / (vmin + vc) + TOL) + 1
        lead = (m_lo < m_he) & (m_lo <= m_hi) & (vmax >= v_low) & (vmax <= v_up)
        a = np.maximum(np.maximum(m_lo, m_he), np.ceil(step_dt / (v_up + vc) - TOL))
        b = np.minimum(np.minimum(m_hi, m_le - 1), np.floor(step_dt / (v_low + vc) + TOL))
        tail_m = np.maximum(m_le, m_lo)
        tail = (tail_m <= m_hi) & (vmin >= v_low) & (vmin <= v_up)
        for q in np.flatnonzero(~into):
            ms = [m_lo[q]] if lead[q] else []
            if np.isfinite(b[q] - a[q]) and b[q] >= a[q]:
                ms += list(np.arange(a[q], b[q] + 1))
            if tail[q]:
                ms.append(tail_m[q])
            for mm in ms:
                v = min(max(step_dt[q] / mm - vc, vmin[q]), vmax[q])
                rows.append((off[q], target[q], l + int(mm), v, two_d[q] / (vc + v)))
    for q in np.flatnonzero(into):
        vg, d = float(gen.goal_speed), dd[q]
        ok = vmin[q] * (1 - TOL) <= vg <= vmax[q] * (1 + TOL) and vg + vc > 0
        ok = ok and vg * vg >= (vc2 + 2 * amin * d) * (1 - TOL) - TOL  # eq. 44
        ok = ok and vg * vg <= (vc2 + 2 * amax * d) * (1 + TOL) + TOL  # eq. 45
        step = 2 * d / max(vg + vc, 1e-300)
        ok = ok and dh[q] <= gen.climb_rate_max * step * (1 + TOL) + TOL
        ok = ok and t_s + step <= sp.horizon * (1 + TOL)
        if ok and l + max(1, int(np.rint(step / dt))) <= sp.nt:
            rows.append((off[q], target[q], l + max(1, int(np.rint(step / dt))), vg, step))
    names = ("offset", "target", "l", "v", "step_time")
    if not rows:
        return {n: np.zeros(0) for n in names}
    cols = list(zip(*rows, strict=True))
    return {n: np.array(c) for n, c in zip(names, cols, strict=True)}
