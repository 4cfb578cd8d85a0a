"""Which static obstacles a batch of segments can possibly meet, by their boxes.

:class:`Broadphase` answers for a batch's box (a sorted sweep over the boxes, or
FCL's AABB tree); :func:`boxes_meeting` then narrows one obstacle's box to the
segments whose own boxes meet it. :class:`TimeBoxes` does the same in space and
time, for boxes that exist over an interval of time (other vehicles' pieces).
"""

from __future__ import annotations

import math

import fcl
import numpy as np


def box_hair(boxes: np.ndarray) -> np.ndarray:
    """How much :func:`boxes_meeting` grows each box ``(..., 2, 3)``: a hair of its size."""
    return 1e-9 * (1.0 + np.abs(boxes).max(axis=(-2, -1)))


def boxes_meeting(lo_t: np.ndarray, hi_t: np.ndarray, box: np.ndarray) -> np.ndarray:
    """Rows whose box [lo, hi] (given per axis, (3, n)) meets ``box`` (2, 3), closed and
    grown by a hair: one axis at a time, each on the survivors of the last."""
    pad = float(box_hair(box))
    b0, b1 = box[0] - pad, box[1] + pad
    rows = np.flatnonzero((lo_t[0] <= b1[0]) & (hi_t[0] >= b0[0]))
    for a in (1, 2):
        if rows.size == 0:
            break
        rows = rows[(lo_t[a, rows] <= b1[a]) & (hi_t[a, rows] >= b0[a])]
    return rows


def boxes_meeting_each(lo_t: np.ndarray, hi_t: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """``(c, n) bool``: whether row n's box (per axis, (3, n)) meets box c of ``boxes``
    ``(c, 2, 3)``, as :func:`boxes_meeting` decides it, all pairs in one broadcast."""
    pad = box_hair(boxes)[:, None]
    b0, b1 = boxes[:, 0] - pad, boxes[:, 1] + pad
    return np.all((lo_t[None] <= b1[:, :, None]) & (hi_t[None] >= b0[:, :, None]), axis=1)


class Broadphase:
    """Which static obstacles can a batch of segments (or points) inside a box meet?

    Box against box, both grown by a small pad, so an obstacle is only ever skipped
    when it is clear of the whole batch. Two implementations give the same answer:

    * ``"sweep"`` (the default): the boxes sorted by their lower x; a query takes
      the slice whose lower x lies in ``[lo_x - widest, hi_x]`` by binary search and
      tests the other axes on that slice in numpy, so its cost follows the slice,
      not the world.
    * ``"tree"``: FCL's dynamic AABB tree; every box a query meets costs a Python
      callback, so it is slow for queries meeting many boxes.

    docs/architecture.md ("Measurements behind the geometry code") has their costs.
    """

    def __init__(self, boxes: dict[int, np.ndarray], method: str = "sweep") -> None:
        self.size = max(boxes) + 1
        self.method = method
        ids = np.array(list(boxes), dtype=np.int64)
        b = np.stack([boxes[i] for i in ids])
        # each box grown by a pad of its own size, as :meth:`near` grows the query
        pad = 1e-6 * np.max(np.abs(b), axis=(1, 2)) + 1e-6
        b = np.stack([b[:, 0] - pad[:, None], b[:, 1] + pad[:, None]], axis=1)
        if method == "sweep":
            order = np.argsort(b[:, 0, 0], kind="stable")
            self._ids, self._boxes = ids[order], np.ascontiguousarray(b[order])
            self._lo_x = np.ascontiguousarray(self._boxes[:, 0, 0])
            self._widest = float(np.max(self._boxes[:, 1, 0] - self._boxes[:, 0, 0]))
            return
        if method != "tree":
            raise ValueError(f"unknown broadphase method {method!r}")
        self._index: dict[int, int] = {}
        objects = []
        self._geoms = []  # keep the geometries alive: contacts name them by identity
        for i, box in zip(ids.tolist(), b, strict=True):
            geom = fcl.Box(*(box[1] - box[0]))
            self._geoms.append(geom)
            self._index[id(geom)] = i
            objects.append(fcl.CollisionObject(geom, fcl.Transform(0.5 * (box[0] + box[1]))))
        self._manager = fcl.DynamicAABBTreeCollisionManager()
        self._manager.registerObjects(objects)
        self._manager.setup()
        self._objects = objects
        # box-box contacts come several to a pair: room for all of them
        self._request = fcl.CollisionRequest(num_max_contacts=16 * len(objects) + 16,
                                             enable_contact=True)

    def near(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """``(size,) bool``: True for obstacles whose box meets the box [lo, hi]."""
        out = np.zeros(self.size, dtype=bool)
        pad = 1e-6 * float(np.max(np.abs(np.concatenate([lo, hi])))) + 1e-6
        lo, hi = np.asarray(lo, float) - pad, np.asarray(hi, float) + pad
        if self.method == "sweep":
            a = int(np.searchsorted(self._lo_x, lo[0] - self._widest, side="left"))
            z = int(np.searchsorted(self._lo_x, hi[0], side="right"))
            if z > a:
                b = self._boxes[a:z]
                meet = np.all((b[:, 0] <= hi) & (b[:, 1] >= lo), axis=1)
                out[self._ids[a:z][meet]] = True
            return out
        query = fcl.CollisionObject(fcl.Box(*(hi - lo)), fcl.Transform(0.5 * (lo + hi)))
        data = fcl.CollisionData(self._request, fcl.CollisionResult())
        self._manager.collide(query, data, fcl.defaultCollisionCallback)
        for contact in data.result.contacts:
            for geom in (contact.o1, contact.o2):
                i = self._index.get(id(geom))
                if i is not None:
                    out[i] = True
        return out


class TimeBoxes:
    """Boxes in ``(x, y, h)``, each over a closed time interval ``[ta, tb]`` (``ta`` may
    be ``-inf``, ``tb`` ``inf``): which can meet a batch of query boxes, and which
    pairs of them share an instant.

    The boxes are registered in a uniform grid over time (the cells as wide as the
    median finite interval, at most :attr:`MAX_BINS` of them; an unbounded interval
    runs to the grid's first or last cell, where every time outside the grid lands).
    A query batch is taken in time order, :attr:`CHUNK` rows at a time: the boxes
    in the cells of the chunk's times, narrowed by the chunk's own bounding box, then
    tested row against box in one broadcast. Boxes and queries meet when their
    closed boxes, grown by a hair, and their closed time intervals do: a box is only
    left out when it is clear of the query.
    """

    MAX_BINS = 4096
    CHUNK = 256

    def __init__(self, lo: np.ndarray, hi: np.ndarray, ta: np.ndarray, tb: np.ndarray) -> None:
        self.lo, self.hi = np.asarray(lo, float), np.asarray(hi, float)
        self.ta, self.tb = np.asarray(ta, float), np.asarray(tb, float)
        m = self.ta.size
        ends = np.concatenate([self.ta, self.tb])
        ends = ends[np.isfinite(ends)]
        t_min, t_max = (float(ends.min()), float(ends.max())) if ends.size else (0.0, 0.0)
        length = self.tb - self.ta
        length = length[np.isfinite(length)]
        width = max(float(np.median(length)) if length.size else 0.0,
                    (t_max - t_min) / self.MAX_BINS)
        self._origin = t_min
        self._width = width if width > 0 else 1.0
        self._bins = int((t_max - t_min) // self._width) + 1
        first, last = self._bin(self.ta), self._bin(self.tb)
        count = np.maximum(last - first + 1, 0)
        ids = np.repeat(np.arange(m), count)
        starts = np.cumsum(count) - count
        cell = first[ids] + (np.arange(ids.size) - starts[ids])
        self._entries = ids[np.argsort(cell, kind="stable")]
        self._ptr = np.concatenate([[0], np.cumsum(np.bincount(cell, minlength=self._bins))])
        self._pad = float(box_hair(np.stack([self.lo, self.hi], axis=1)).max()) if m else 0.0
        self._sides = np.column_stack([self.lo, self.ta, -self.hi, -self.tb])

    def _bin(self, t: np.ndarray) -> np.ndarray:
        with np.errstate(invalid="ignore"):
            cell = np.floor((np.asarray(t, float) - self._origin) / self._width)
        cell = np.nan_to_num(cell, nan=0.0, posinf=self._bins - 1, neginf=0.0)
        return np.clip(cell, 0, self._bins - 1).astype(np.int64)

    def _cell(self, t: float) -> int:
        """:meth:`_bin` of one time."""
        cell = (t - self._origin) / self._width
        if not cell > 0:  # also nan
            return 0
        return min(int(cell), self._bins - 1) if math.isfinite(cell) else self._bins - 1

    def candidates(self, lo: np.ndarray, hi: np.ndarray, ta: np.ndarray, tb: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
        """Every (query row, box) whose boxes and time intervals meet: query boxes
        ``[lo, hi]`` ``(k, 3)`` over ``[ta, tb]`` ``(k,)``; ``rows, boxes`` ``(p,)``."""
        k = ta.size
        if k == 0 or self.ta.size == 0:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        pad = max(self._pad, 1e-9 * (1.0 + max(float(np.abs(lo).max()), float(np.abs(hi).max()))))
        # a box and a query meet when box_lo <= query_hi and -box_hi <= -query_lo on
        # every axis and in time: one comparison of 8 columns
        order = np.argsort(ta, kind="stable") if k > self.CHUNK else np.arange(k)
        rows_out, boxes_out = [], []
        for c in range(0, k, self.CHUNK):
            r = order[c:c + self.CHUNK]
            q_lo, q_hi = lo[r] - pad, hi[r] + pad
            t_lo, t_hi = float(ta[r].min()), float(tb[r].max())
            b0, b1 = self._cell(t_lo), self._cell(t_hi)
            ids = self._entries[self._ptr[b0]:self._ptr[b1 + 1]]
            if b1 > b0:
                ids = np.unique(ids)
            union = np.concatenate([q_hi.max(axis=0), [t_hi], -q_lo.min(axis=0), [-t_lo]])
            ids = ids[np.all(self._sides[ids] <= union, axis=1)]
            if ids.size == 0:
                continue
            q = np.column_stack([q_hi, tb[r], -q_lo, -ta[r]])
            i, j = np.nonzero(np.all(self._sides[ids][None] <= q[:, None], axis=2))
            rows_out.append(r[i])
            boxes_out.append(ids[j])
        if not rows_out:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        return np.concatenate(rows_out), np.concatenate(boxes_out)

    def pairs_in_time(self) -> tuple[np.ndarray, np.ndarray]:
        """Every pair of boxes ``(p, q)``, ``p != q``, whose closed time intervals meet,
        each pair once: a sweep over the boxes sorted by ``ta`` (each meets the ones
        after it that start before it ends)."""
        order = np.argsort(self.ta, kind="stable")
        ta = self.ta[order]
        m = ta.size
        end = np.searchsorted(ta, self.tb[order], "right")
        count = np.maximum(end - np.arange(1, m + 1), 0)
        i = np.repeat(np.arange(m), count)
        starts = np.cumsum(count) - count
        j = i + 1 + (np.arange(i.size) - starts[i])
        return order[i], order[j]
