"""Joined areas: the polygons of one zone (or of one intent's like volumes) as whole prisms.

Obstacles are open sets, so two prisms that share a wall leave that wall free: a
flight along it touches both and enters neither. The parts of one area (the
polygons of a GeoJSON MultiPolygon, the halves of a zone cut at the antimeridian,
an intent's volumes side by side) must therefore become prisms over their union,
not one prism each. :func:`joined_areas` does that, in four steps:

1. **Unwrap.** Every longitude is moved by 360 degrees where that brings it within
   180 degrees of the origin's (:func:`unwrapped`), so a ring around the
   antimeridian is continuous around the origin's meridian and the two halves of
   a cut zone share their cut edge exactly (180 and -180 become one number).
2. **Snap.** Parts within :data:`JOIN_TOLERANCE` degrees of each other (and, in
   turn, of those) are one group; in a group, each part's vertices within that tolerance of another
   part's vertices move onto them and the other part's vertices within it of an
   edge are inserted into that edge (``shapely.snap``, both ways), so a hair of a
   gap in the file's numbers closes and edges that meet share their vertices.
   This is done on latitudes and longitudes, before projecting, so the projection
   sees the same numbers on both sides of a seam and places them identically.
3. **Join.** The group's parts, projected to the local frame
   (:func:`traj4d.geography.to_local` at the origin's height), are joined there
   with ``shapely.union_all``: the joined area is the union of the prisms the
   parts would make alone. Parts that touch only at a point stay separate areas
   (the point is no inside of their union either).
4. **Split holes.** A prism's footprint is a simple polygon, so an area with holes
   (written with them, or closed into a ring by the join) is cut into simple
   pieces that *overlap* (:func:`simple_pieces`): the union of their open
   insides is the area's open inside, with no seam.

A part alone in its group, without holes, is projected as written and nothing
else: zones away from other parts are placed exactly as without this module.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from ..geography import Origin, to_local

__all__ = ["JOIN_TOLERANCE", "MAX_PIECES", "Area", "AreaError", "joined_areas",
           "simple_pieces", "unwrapped"]

#: degrees: parts of one area this close are joined, their vertices snapped onto
#: each other (1e-9 degrees is at most 0.11 mm on the ground)
JOIN_TOLERANCE = 1e-9
#: the most simple pieces one area with holes is split into
MAX_PIECES = 64

LonLat = tuple[float, float]
Ring = Sequence[LonLat]  # open: the closing position not repeated
Point = tuple[float, float]


class AreaError(ValueError):
    """Parts that cannot be made into prisms; the text is the rule broken, ``part``
    the index of the part it concerns (the first of the area's)."""

    def __init__(self, rule: str, part: int) -> None:
        super().__init__(rule)
        self.part = part


@dataclass(frozen=True, slots=True)
class Area:
    """One joined area: ``sources``, the indices of the parts it holds (ascending), and
    ``pieces``, its simple polygons in the local frame (one unless it has holes)."""

    sources: tuple[int, ...]
    pieces: tuple[tuple[Point, ...], ...]


def unwrapped(lon: float, origin_lon: float) -> float:
    """``lon`` moved by 360 degrees when that brings it within 180 of ``origin_lon``
    (both within [-180, 180]; exact: 180 - 360 is -180)."""
    if lon - origin_lon > 180.0:
        return lon - 360.0
    if lon - origin_lon < -180.0:
        return lon + 360.0
    return lon


def _project(ring: Ring, origin: Origin, units: str) -> list[Point]:
    lon, lat = zip(*ring, strict=True)
    x, y, _ = to_local(list(lat), list(lon), [origin.alt] * len(lat), origin, units)
    return list(zip(x.tolist(), y.tolist(), strict=True))


def _neighbours(polygons: list[Any]) -> list[list[int]]:
    """For each part, the other parts within :data:`JOIN_TOLERANCE` of it, ascending."""
    import shapely

    near: list[set[int]] = [set() for _ in polygons]
    pairs = shapely.STRtree(polygons).query(polygons, predicate="dwithin",
                                            distance=JOIN_TOLERANCE)
    for i, j in zip(*pairs.tolist(), strict=True):
        if i != j:
            near[i].add(j)
            near[j].add(i)
    return [sorted(n) for n in near]


def _groups(near: list[list[int]]) -> list[list[int]]:
    """The parts joined through neighbours, transitively: each group ascending, the
    groups by their first part."""
    group = [-1] * len(near)
    groups: list[list[int]] = []
    for first in range(len(near)):
        if group[first] >= 0:
            continue
        members, stack = [], [first]
        group[first] = len(groups)
        while stack:
            i = stack.pop()
            members.append(i)
            for j in near[i]:
                if group[j] < 0:
                    group[j] = len(groups)
                    stack.append(j)
        groups.append(sorted(members))
    return groups


def _snapped(polygons: dict[int, Any], near: list[list[int]]) -> dict[int, Any]:
    """A group's parts snapped onto their neighbours (step 2), in order, twice: the
    second round inserts into the earlier parts the vertices the later ones moved to."""
    import shapely

    out = dict(polygons)
    for _ in range(2):
        for i in out:
            others = shapely.GeometryCollection([out[j] for j in near[i]])
            out[i] = shapely.snap(out[i], others, JOIN_TOLERANCE)
    return out


def _rings_of(polygon: Any) -> list[list[LonLat]]:
    return [list(r.coords)[:-1] for r in (polygon.exterior, *polygon.interiors)]


def _local_polygon(rings: Sequence[Ring], origin: Origin, units: str) -> Any:
    import shapely

    shell, *holes = (_project(r, origin, units) for r in rings)
    return shapely.Polygon(shell, holes)


def _polygons_of(geometry: Any) -> list[Any]:
    """The polygons of a shapely result with area (dropping lines and points)."""
    import shapely

    return [g for g in shapely.get_parts(geometry)
            if g.geom_type == "Polygon" and g.area > 0.0]


def simple_pieces(polygon: Any, part: int = 0) -> list[Any]:
    """Simple (hole-free) polygons whose open insides together are ``polygon``'s.

    Each round takes the piece's widest hole (``x0 <= x <= x1``) and cuts the piece
    into the part left of ``c + w`` and the part right of ``c - w`` (``c`` the hole's
    middle, ``w`` a quarter of its width): both lines cross the hole, which opens it
    in both parts, and the parts overlap in a strip ``2 w`` wide, so every point of
    the piece's inside is inside one part or the other (none lies only on their
    borders). A part holds no hole the piece did not, so every round removes one.
    :class:`AreaError` (about ``part``) beyond :data:`MAX_PIECES`.
    """
    import shapely

    todo, done = [polygon], []
    while todo:
        piece = todo.pop(0)
        if not piece.interiors:
            done.append(piece)
            continue
        widths = [h.bounds[2] - h.bounds[0] for h in piece.interiors]
        hole = piece.interiors[widths.index(max(widths))]
        x0, _, x1, _ = hole.bounds
        c, w = 0.5 * (x0 + x1), 0.25 * (x1 - x0)
        bx0, by0, bx1, by1 = piece.bounds
        pad = 1.0 + (bx1 - bx0) + (by1 - by0)
        left = piece.intersection(shapely.box(bx0 - pad, by0 - pad, c + w, by1 + pad))
        right = piece.intersection(shapely.box(c - w, by0 - pad, bx1 + pad, by1 + pad))
        todo = _polygons_of(left) + _polygons_of(right) + todo
        if len(done) + len(todo) > MAX_PIECES:
            raise AreaError(f"has too many holes: it would be more than {MAX_PIECES}"
                            " prisms; split the area", part)
    return done


def _piece_points(polygon: Any) -> tuple[Point, ...]:
    return tuple((float(x), float(y)) for x, y in list(polygon.exterior.coords)[:-1])


def _area(sources: tuple[int, ...], polygon: Any) -> Area:
    return Area(sources, tuple(_piece_points(p) for p in simple_pieces(polygon, sources[0])))


def joined_areas(parts: Sequence[Sequence[Ring]], origin: Origin, units: str) -> list[Area]:
    """The areas of ``parts`` (each a polygon: its outer ring, then its holes, in
    longitude and latitude, rings open), joined and placed in the local frame as the
    module's text says; ordered by their first part."""
    import shapely

    rings = [[[(unwrapped(lon, origin.lon), lat) for lon, lat in r] for r in p] for p in parts]
    lonlat = [shapely.Polygon(p[0], p[1:]) for p in rings] if len(rings) > 1 else []
    near = _neighbours(lonlat) if lonlat else [[] for _ in rings]
    areas: list[Area] = []
    for group in _groups(near):
        if len(group) == 1:
            (i,) = group
            if len(rings[i]) == 1:  # alone and simple: as written
                areas.append(Area((i,), (tuple(_project(rings[i][0], origin, units)),)))
            else:
                areas.append(_area((i,), _local_polygon(rings[i], origin, units)))
            continue
        snapped = _snapped({i: lonlat[i] for i in group}, near)
        local = {i: _local_polygon(_rings_of(p), origin, units) for i, p in snapped.items()}
        for i, p in local.items():
            if not p.is_valid:
                raise AreaError(f"is not a valid polygon in the local frame once snapped to"
                                f" its neighbours: {shapely.is_valid_reason(p)}", i)
        for polygon in _polygons_of(shapely.union_all(list(local.values()))):
            sources = tuple(i for i, p in local.items()
                            if polygon.relate_pattern(p, "2********"))  # insides overlap
            areas.append(_area(sources, polygon))
    areas.sort(key=lambda a: a.sources)
    return areas
