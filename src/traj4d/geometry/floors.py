"""An obstacle standing on the ground, its floor lowered below it: the same above it.

The floor face of an obstacle standing on the ground lies on the ground, so a flight
at h = 0 under it would touch it and enter nothing (PAPER-NOTES 13). Lowering the
floor to a little below h = 0 puts h = 0 under it inside the obstacle, and changes
nothing where a flight can be (h >= 0): the new shape continues the old one's sides
straight down (a cuboid's or a prism's walls, a cone's or a pyramid's slanted
sides). This closes the seam with the ground as the hair of :mod:`.contact` does,
but keeps every other face touchable and the obstacle tested exactly, without a
margin.

Only an upright pose (``phi = theta = 0``, the floor horizontal) of a cuboid, a
cylinder (or cone), a pyramid or a prism is lowered, and only with a constant
floor height and height; the depth is a power of two chosen so that the top and
the apex stay exactly where they were (checked in exact rational arithmetic).
Anything else gets ``None``: the caller keeps it a hair away instead.
"""

from __future__ import annotations

import math
from dataclasses import replace
from fractions import Fraction

from .motion import Constant, ObstacleSpec

#: doublings of the depth tried before an obstacle is given up (kept a hair away)
_TRIES = 8


def _constant(f) -> float | None:
    return f.c if type(f) is Constant else None


def _depths(floor: float, depth: float):
    """Powers of two taking the floor from ``floor`` to at most ``-depth``."""
    e = 2.0 ** math.ceil(math.log2(max(floor + depth, depth)))
    for _ in range(_TRIES):
        yield e
        e *= 2


def lowered(spec: ObstacleSpec, depth: float) -> ObstacleSpec | None:
    """``spec`` with its floor at or below ``-depth`` and every point above its old
    floor as it was (None: not an upright kind that can be lowered exactly)."""
    if spec.kind == "prism":
        floor, ceiling = (_constant(f) for f in spec.dims)
        if floor is None or ceiling is None:
            return None
        new = min(floor, 0.0) - next(_depths(floor, depth))
        return replace(spec, dims=(Constant(new), spec.dims[1])) if new < ceiling else None
    if spec.kind not in ("cuboid", "cylinder", "pyramid"):
        return None
    phi, theta = (_constant(a) for a in spec.angles[:2])
    h = _constant(spec.anchor[2])
    tall = _constant(spec.dims[2])
    if phi != 0.0 or theta != 0.0 or h is None or tall is None:
        return None
    if spec.kind == "cuboid":  # the anchor is the centre, the third size the full height
        floor, top = h - tall / 2, Fraction(h) + Fraction(tall) / 2
        for e in _depths(floor, depth):
            h2, tall2 = h - e / 2, tall + e
            if Fraction(h2) + Fraction(tall2) / 2 == top and h2 - tall2 / 2 <= -depth:
                return _with(spec, h2, {2: tall2})
        return None
    # cylinder, pyramid: the anchor is the centre of the floor, the third size the height
    top = Fraction(h) + Fraction(tall)
    for e in _depths(h, depth):
        h2, tall2 = h - e, tall + e
        if Fraction(h2) + Fraction(tall2) != top or h2 > -depth:
            continue
        if spec.kind == "pyramid":  # the base grows with the height: the same apex and sides
            a, b = (_constant(f) for f in spec.dims[:2])
            if a is None or b is None:
                return None
            return _with(spec, h2, {0: a * tall2 / tall, 1: b * tall2 / tall, 2: tall2})
        rb, rt = (_constant(f) for f in spec.dims[:2])
        if rb is None or rt is None:
            return None
        rb2 = rb if rb == rt else rb + (rb - rt) * e / tall  # the same cone, continued
        return _with(spec, h2, {0: rb2, 2: tall2}) if rb2 > 0 else None
    return None


def _with(spec: ObstacleSpec, h: float, dims: dict[int, float]) -> ObstacleSpec:
    anchor = (spec.anchor[0], spec.anchor[1], Constant(h))
    new = tuple(Constant(dims[k]) if k in dims else f for k, f in enumerate(spec.dims))
    return replace(spec, anchor=anchor, dims=new)
