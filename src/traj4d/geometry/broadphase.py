"""Which static obstacles a batch of segments can possibly meet, by their boxes.

:class:`Broadphase` answers for the whole batch's box (FCL's AABB tree, or numpy
for a handful of obstacles); :func:`boxes_meeting` then narrows one obstacle's
box to the segments whose own boxes meet it.
"""

from __future__ import annotations

import fcl
import numpy as np


def boxes_meeting(lo_t: np.ndarray, hi_t: np.ndarray, box: np.ndarray) -> np.ndarray:
    """Rows whose box [lo, hi] (given per axis, (3, n)) meets ``box`` (2, 3), closed and
    grown by a hair: one axis at a time, each on the survivors of the last."""
    pad = 1e-9 * (1.0 + float(np.abs(box).max()))
    b0, b1 = box[0] - pad, box[1] + pad
    rows = np.flatnonzero((lo_t[0] <= b1[0]) & (hi_t[0] >= b0[0]))
    for a in (1, 2):
        if rows.size == 0:
            break
        rows = rows[(lo_t[a, rows] <= b1[a]) & (hi_t[a, rows] >= b0[a])]
    return rows


class Broadphase:
    """FCL's dynamic AABB tree over the static obstacles' boxes: which obstacles can
    a batch of segments (or points) inside a box possibly meet?

    Box against box is exact in FCL, and both boxes are grown by a small margin,
    so an obstacle is only ever skipped when it is clear of the whole batch. Below
    ``TREE_FROM`` obstacles the same test runs on the stacked boxes in numpy: a
    tree query costs about 0.1 ms, which the search would pay once per batch of
    grid points for a handful of boxes.
    """

    TREE_FROM = 32  # obstacles; below this the boxes are tested in numpy

    def __init__(self, boxes: dict[int, np.ndarray]) -> None:
        self.size = max(boxes) + 1
        self._boxes = None
        if len(boxes) < self.TREE_FROM:
            self._ids = np.array(list(boxes))
            self._boxes = np.stack([boxes[i] for i in self._ids])
            self._pad = 1e-6 * float(np.max(np.abs(self._boxes))) + 1e-6
            return
        self._index: dict[int, int] = {}
        objects = []
        self._geoms = []  # keep the geometries alive: contacts name them by identity
        for i, box in boxes.items():
            lo, hi = box[0], box[1]
            pad = 1e-6 * float(np.max(np.abs(box))) + 1e-6
            geom = fcl.Box(*(hi - lo + 2 * pad))
            self._geoms.append(geom)
            self._index[id(geom)] = i
            objects.append(fcl.CollisionObject(geom, fcl.Transform(0.5 * (lo + hi))))
        self._manager = fcl.DynamicAABBTreeCollisionManager()
        self._manager.registerObjects(objects)
        self._manager.setup()
        self._objects = objects
        # box-box contacts come several to a pair: room for all of them
        self._request = fcl.CollisionRequest(num_max_contacts=16 * len(objects) + 16,
                                             enable_contact=True)

    def near(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """``(size,) bool``: True for obstacles whose box meets the box [lo, hi]."""
        if self._boxes is not None:  # a handful of boxes: one numpy test beats a tree query
            b = self._boxes
            out = np.zeros(self.size, dtype=bool)
            out[self._ids] = np.all((b[:, 0] <= hi + self._pad) & (b[:, 1] >= lo - self._pad),
                                    axis=1)
            return out
        out = np.zeros(self.size, dtype=bool)
        pad = 1e-6 * float(np.max(np.abs(np.concatenate([lo, hi])))) + 1e-6
        query = fcl.CollisionObject(fcl.Box(*(hi - lo + 2 * pad)), fcl.Transform(0.5 * (lo + hi)))
        data = fcl.CollisionData(self._request, fcl.CollisionResult())
        self._manager.collide(query, data, fcl.defaultCollisionCallback)
        for contact in data.result.contacts:
            for geom in (contact.o1, contact.o2):
                i = self._index.get(id(geom))
                if i is not None:
                    out[i] = True
        return out

