"""Which static obstacles a batch of segments can possibly meet, by their boxes.

:class:`Broadphase` answers for a batch's box (a sorted sweep over the boxes, or
FCL's AABB tree); :func:`boxes_meeting` then narrows one obstacle's box to the
segments whose own boxes meet it.
"""

from __future__ import annotations

import fcl
import numpy as np


def _hair(boxes: np.ndarray) -> np.ndarray:
    """How much :func:`boxes_meeting` grows each box ``(..., 2, 3)``: a hair of its size."""
    return 1e-9 * (1.0 + np.abs(boxes).max(axis=(-2, -1)))


def boxes_meeting(lo_t: np.ndarray, hi_t: np.ndarray, box: np.ndarray) -> np.ndarray:
    """Rows whose box [lo, hi] (given per axis, (3, n)) meets ``box`` (2, 3), closed and
    grown by a hair: one axis at a time, each on the survivors of the last."""
    pad = float(_hair(box))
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
    pad = _hair(boxes)[:, None]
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
