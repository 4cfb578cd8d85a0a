"""A seam between two obstacles, or between an obstacle and the ground, is no passage.

Obstacles are open sets (PAPER-NOTES 13), so without the contact rule a flight along
the face two abutting obstacles share, or at h = 0 under an obstacle standing on the
ground, touches each and enters none. The loader finds the obstacles that touch or
overlap and those on the ground (:mod:`traj4d.geometry.contact`) and keeps the
vehicle a hair away from each; a lone obstacle is grazed as before.
"""

from __future__ import annotations

import itertools
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from traj4d.geometry.contact import contact_tolerance, find_contacts
from traj4d.geometry.motion import constant_spec
from traj4d.geometry.world import World
from traj4d.options import StopCondition
from traj4d.scenario import load_scenario
from traj4d.search.astar import Weighting, plan_search

from .test_zones import collection, feature, polygon, scenario


def fig10(obstacles: list[dict[str, Any]], **top: Any) -> dict[str, Any]:
    """paper-fig10's document with these obstacles (``top`` replaces top-level keys)."""
    from importlib.resources import files

    text = (files("traj4d") / "scenarios" / "paper-fig10.yaml").read_text()
    doc = yaml.safe_load(text)
    doc["obstacles"] = obstacles
    doc.update(top)
    return doc


def search(doc_or_scenario: Any, weight: float):
    s = doc_or_scenario if hasattr(doc_or_scenario, "world") else load_scenario(doc_or_scenario)
    return s, plan_search(s, Weighting(weight=weight), stop=StopCondition(time_limit=300))


def cuboid(name: str, center, size, **more: Any) -> dict[str, Any]:
    return {"name": name, "type": "cuboid", "center": list(center), "size": list(size), **more}


WALL = [cuboid("left", [5000, -1000, 1250], [400, 2000, 2500]),
        cuboid("right", [5000, 1000, 1250], [400, 2000, 2500])]


def crossing(out, x0: float = 4800.0, x1: float = 5200.0) -> np.ndarray:
    """The coarse path's points densely sampled, those with x0 <= x <= x1."""
    p = np.asarray(out.points, float)
    dense = np.concatenate([p[k] + np.linspace(0, 1, 50)[:, None] * (p[k + 1] - p[k])
                            for k in range(len(p) - 1)])
    return dense[(dense[:, 0] >= x0) & (dense[:, 0] <= x1)]


# -- the failing cases ---------------------------------------------------------------
@pytest.mark.parametrize("weight", [100.0, 1.0])
def test_a_wall_of_two_abutting_cuboids_is_closed(weight: float) -> None:
    s, out = search(fig10(WALL), weight)
    assert s.contacts.pairs == (("left", "right"),)
    assert str(out.status) == "no_path"


def test_a_stack_of_two_blocks_sharing_a_horizontal_face_is_closed() -> None:
    stack = [cuboid("low", [5000, 0, 625], [400, 4000, 1250]),
             cuboid("high", [5000, 0, 1875], [400, 4000, 1250])]
    s, out = search(fig10(stack), 100.0)
    assert s.contacts.pairs == (("low", "high"),)
    assert str(out.status) == "no_path"


def test_a_low_wall_of_two_blocks_is_flown_over() -> None:
    low = [cuboid("left", [5000, -1000, 500], [400, 2000, 1000]),
           cuboid("right", [5000, 1000, 500], [400, 2000, 1000])]
    _, out = search(fig10(low), 100.0)
    assert str(out.status) == "ok"
    assert crossing(out)[:, 2].min() >= 1000.0


def test_a_wall_on_the_ground_is_not_flown_under() -> None:
    s, out = search(fig10([cuboid("wall", [5000, 0, 500], [400, 4000, 1000])]), 100.0)
    assert s.contacts.grounded == ("wall",) and s.contacts.pairs == ()
    assert s.contacts.lowered == ("wall",) and s.obstacles[0].margin == 0.0
    assert str(out.status) == "ok"
    assert crossing(out)[:, 2].min() >= 1000.0  # over it, never under at h = 0


def test_a_zone_with_floor_0_is_not_flown_under(tmp_path: Path) -> None:
    # a concave (U-shaped) zone across the whole space, from the ground up
    u = [(1500, -2000), (2500, -2000), (2500, 2000), (1500, 2000), (1500, 1000),
         (2000, 1000), (2000, -1000), (1500, -1000)]
    path = scenario(tmp_path, collection(feature(polygon(u), floor=0)))
    s = load_scenario(path)
    assert s.contacts.grounded == tuple(o.name for o in s.obstacles)
    _, out = search(s, 100.0)
    assert str(out.status) == "no_path"


def test_a_lone_obstacle_is_still_grazed() -> None:
    # a block whose side face the straight line at y = 0 runs along: touching is free
    graze = [cuboid("block", [5000, 600, 1250], [400, 1200, 500])]
    s = load_scenario(fig10(graze))
    assert s.contacts.pairs == () and s.contacts.grounded == ()
    assert s.obstacles[0].margin == 0.0
    p0, p1 = np.array([[4000.0, 0, 1250]]), np.array([[6000.0, 0, 1250]])
    assert s.world.segments_free_static(p0, p1)[0]
    _, out = search(s, 100.0)
    assert str(out.status) == "ok"


# -- every kind, touching ------------------------------------------------------------
def _shape(kind: str, x: float, lo: float, hi: float) -> dict[str, Any]:
    """One obstacle of ``kind`` 200 wide, from h = lo to h = hi, centred on (x, 0)."""
    mid, tall = 0.5 * (lo + hi), hi - lo
    if kind == "ellipsoid":
        return {"type": kind, "center": [x, 0, mid], "semi_axes": [100, 100, tall / 2]}
    if kind == "cuboid":
        return {"type": kind, "center": [x, 0, mid], "size": [200, 200, tall]}
    if kind == "cylinder":
        return {"type": kind, "base": [x, 0, lo], "radius_bottom": 100, "radius_top": 100,
                "height": tall}
    if kind == "cone":
        return {"type": "cylinder", "base": [x, 0, lo], "radius_bottom": 100, "radius_top": 0,
                "height": tall}
    if kind == "pyramid":
        return {"type": kind, "base": [x, 0, lo], "base_size": [200, 200], "height": tall}
    if kind == "mesh":
        return {"type": kind, "file": "cube.stl", "position": [x, 0, mid], "scale": tall}
    assert kind == "prism"
    return {"type": kind, "polygon": [[x - 100, -100], [x + 100, -100], [x + 100, 100],
                                      [x - 100, 100]], "floor": lo, "ceiling": hi}


KINDS = ["ellipsoid", "cuboid", "cylinder", "cone", "pyramid", "mesh", "prism"]


@pytest.fixture(scope="module")
def cube_dir(tmp_path_factory) -> Path:
    import trimesh

    folder = tmp_path_factory.mktemp("mesh")
    trimesh.creation.box(extents=(1.0, 1.0, 1.0)).export(folder / "cube.stl")
    return folder


@pytest.mark.parametrize("lower,upper", list(itertools.product(KINDS, KINDS)))
def test_every_kind_pair_stacked_touching_is_a_pair(lower: str, upper: str,
                                                    cube_dir: Path) -> None:
    obstacles = [{"name": "a", **_shape(lower, 5000, 100, 300)},
                 {"name": "b", **_shape(upper, 5000, 300, 500)}]
    s = load_scenario(fig10(obstacles), base_dir=cube_dir)
    assert s.contacts.pairs == (("a", "b"),)
    assert s.contacts.grounded == ()
    assert [o.margin for o in s.obstacles] == [s.contacts.hair] * 2
    # along the contact plane through the touching point: refused now
    p0, p1 = np.array([[4850.0, 0, 300]]), np.array([[5150.0, 0, 300]])
    assert not s.world.segments_free_static(p0, p1)[0]
    if "mesh" not in (lower, upper):  # a mesh counts a touch as a hit anyway
        bare = World(tuple(replace(o, margin=0.0) for o in s.obstacles))
        assert bare.segments_free_static(p0, p1)[0]


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_apart_makes_no_pair_and_on_the_ground_stands(kind: str,
                                                                 cube_dir: Path) -> None:
    apart = [{"name": "a", **_shape(kind, 5000, 100, 300)},
             {"name": "b", **_shape(kind, 5000, 301, 500)}]
    s = load_scenario(fig10(apart), base_dir=cube_dir)
    assert s.contacts.pairs == () and s.contacts.grounded == ()
    assert [o.margin for o in s.obstacles] == [0.0, 0.0]
    grounded = [{"name": "g", **_shape(kind, 5000, 0, 300)}]
    s = load_scenario(fig10(grounded), base_dir=cube_dir)
    assert s.contacts.grounded == ("g",)
    under, top = np.array([[5000.0, 0.0, 0.0]]), np.array([[5000.0, 0.0, 300.0]])
    assert not s.world.points_free(under)[0]  # h = 0 under it: refused
    if kind in ("ellipsoid", "mesh"):  # kept a hair away
        assert s.contacts.kept_apart == ("g",) and s.obstacles[0].margin == s.contacts.hair
    else:  # its floor lowered below the ground, the rest touchable as before
        assert s.contacts.lowered == ("g",) and s.obstacles[0].margin == 0.0
        assert s.world.points_free(top)[0]  # its top face or apex: touching is free
        box = s.world.static_box(0)
        assert box[0, 2] < -s.contacts.tolerance and box[1, 2] == 300.0


def test_an_obstacle_reaching_into_the_ground_needs_no_hair() -> None:
    # convex and well below h = 0: h = 0 under it is inside it
    s = load_scenario(fig10([cuboid("deep", [5000, 0, 400], [400, 4000, 1000])]))
    assert s.contacts.grounded == () and s.obstacles[0].margin == 0.0
    p = np.array([[5000.0, 0.0, 0.0]])
    assert not s.world.points_free(p)[0]


def test_overlapping_and_near_obstacles_are_pairs_far_ones_not() -> None:
    tol = contact_tolerance(10000, 2500, 2500)
    a = constant_spec("cuboid", "a", [5000, 0, 500], [200, 200, 200])
    for gap, paired in ((-50.0, True), (0.0, True), (0.5 * tol, True), (2 * tol, False)):
        b = constant_spec("ellipsoid", "b", [5000, 0, 700 + gap], [100, 100, 100])
        found = find_contacts([a, b], tol, 200.0)
        assert (found.pairs == ((0, 1),)) is paired, gap


def _overlapping(*specs) -> tuple[int, ...]:
    tol = contact_tolerance(10000, 2500, 2500)
    return find_contacts(list(specs), tol, 200.0).kept_apart()


def test_two_overlapping_convex_obstacles_need_no_hair_unless_a_third_meets_both() -> None:
    a = constant_spec("cuboid", "a", [5000, 0, 500], [200, 200, 200])
    b = constant_spec("ellipsoid", "b", [5000, 0, 650], [100, 100, 100])  # sunk 50 into a
    assert _overlapping(a, b) == ()
    c = constant_spec("cuboid", "c", [5000, 150, 600], [100, 100, 100])  # meets both
    assert _overlapping(a, b, c) == (0, 1, 2)
    far = constant_spec("cuboid", "far", [2000, 0, 600], [100, 100, 100])
    assert _overlapping(a, b, far) == ()
    # both reaching the ground: the ground is the third body
    low_a = constant_spec("cuboid", "a", [5000, 0, 90], [200, 200, 200])
    low_b = constant_spec("ellipsoid", "b", [5000, 60, 60], [100, 100, 100])
    assert _overlapping(low_a, low_b) == (0, 1)
    # merely touching: a hair, whatever else
    touching = constant_spec("ellipsoid", "b", [5000, 0, 700], [100, 100, 100])
    assert _overlapping(a, touching) == (0, 1)


def test_three_overlapping_slabs_leave_no_seam_line() -> None:
    # three slabs whose faces meet on the line x = 5000, h = 1000 with outward normals
    # 120 degrees apart, each overlapping the other two: the line lies in none of them,
    # yet every point around it is inside one; no pair merely touches
    slabs = []
    for k, phi in enumerate((90.0, -30.0, -150.0)):  # the local z axis (sin phi, 0, cos phi)
        n = np.array([np.sin(np.radians(phi)), 0.0, np.cos(np.radians(phi))])
        centre = np.array([5000.0, 0.0, 1000.0]) - 300.0 * n
        slabs.append({"name": f"s{k}", "type": "cuboid", "center": centre.tolist(),
                      "size": [800, 4000, 600], "phi": phi})
    s = load_scenario(fig10(slabs))
    assert len(s.contacts.pairs) == 3
    assert s.contacts.kept_apart == ("s0", "s1", "s2")
    bare = World(tuple(replace(o, margin=0.0) for o in s.obstacles))
    p0, p1 = np.array([[5000.0, -1000.0, 1000.0]]), np.array([[5000.0, 1000.0, 1000.0]])
    assert bare.segments_free_static(p0, p1)[0]  # the seam line, in no open slab
    assert not s.world.segments_free_static(p0, p1)[0]


def test_the_margin_is_kept_when_it_is_larger_than_the_hair() -> None:
    wall = [{**w, "margin": 5} for w in WALL]
    s = load_scenario(fig10(wall))
    assert [o.margin for o in s.obstacles] == [5.0, 5.0]
    assert s.contacts.kept_apart == () and s.contacts.lowered == ()  # nothing more needed
    assert [o.anchor[2].c for o in s.obstacles] == [1250.0, 1250.0]


def test_a_tilted_block_on_the_ground_keeps_a_hair() -> None:
    tilted = [cuboid("t", [5000, 0, 500], [400, 1000, 4000], theta=90)]  # on its side
    s = load_scenario(fig10(tilted))
    assert s.contacts.grounded == ("t",) and s.contacts.kept_apart == ("t",)
    assert not s.world.points_free(np.array([[5000.0, 0.0, 0.0]]))[0]


def test_a_slab_sliding_on_the_ground_is_lowered_and_its_top_still_touched() -> None:
    slab = [cuboid("slab", ["5000 + 0.1*t", 0, 125], [400, 4000, 250])]
    s = load_scenario(fig10(slab))
    assert s.contacts.lowered == ("slab",) and s.obstacles[0].margin == 0.0
    top, under = np.array([[5000.0, 0.0, 250.0]]), np.array([[5000.0, 0.0, 0.0]])
    assert s.world.points_free(top, 0.0)[0] and not s.world.points_free(under, 0.0)[0]


# -- moving and windowed -------------------------------------------------------------
#: a coarser grid: a no_path with time-dependent obstacles is proven by exhausting it
SMALL = {"nx": 6, "ny": 4, "nh": 3, "nt": 20, "horizon": 200, "depth": 2}


def test_a_wall_with_one_half_sliding_along_the_seam_is_closed() -> None:
    wall = [cuboid("left", ["5000 + 0.1*t", -1000, 1250], [400, 2000, 2500]), WALL[1]]
    s, out = search(fig10(wall, grid=SMALL), 100.0)
    assert s.contacts.pairs == (("left", "right"),)
    assert str(out.status) == "no_path"


def test_moving_obstacles_far_apart_make_no_pair() -> None:
    far = [cuboid("mover", [2000, "-1000 + 0.1*t", 1250], [400, 400, 400]), WALL[1]]
    s = load_scenario(fig10(far))
    assert s.contacts.pairs == ()


def test_a_wall_of_two_windowed_halves_is_closed_while_both_exist() -> None:
    wall = [{**w, "active": [0, 400]} for w in WALL]
    s, out = search(fig10(wall, grid=SMALL), 100.0)
    assert s.contacts.pairs == (("left", "right"),)
    assert str(out.status) == "no_path"


@pytest.mark.parametrize("windows,paired", [(([0, 50], [60, 200]), False),
                                            (([0, 50], [50, 200]), True),
                                            (([0, 50], None), True),
                                            (([300, 400], None), False)])
def test_windows_that_never_overlap_make_no_pair(windows, paired: bool) -> None:
    wall = [dict(w) for w in WALL]
    for w, window in zip(wall, windows, strict=True):
        if window is not None:
            w["active"] = window
    s = load_scenario(fig10(wall))
    assert (s.contacts.pairs == (("left", "right"),)) is paired


def test_info_names_the_contacts() -> None:
    from traj4d.scenario.summary import format_scenario_summary

    text = format_scenario_summary(load_scenario(fig10(WALL)))
    assert "1 pair(s) of obstacles touch or overlap: left + right" in text
    assert "2 stand(s) on the ground: left, right" in text
    assert "2 kept 0.01 ft away" in text
    assert "own margin" not in text


# -- the paper examples --------------------------------------------------------------
def test_the_paper_examples_find_only_the_dome_and_the_stadium() -> None:
    for n in (10, 11, 12, 13, 14):
        s = load_scenario(f"paper-fig{n}")
        assert s.contacts.pairs == (("E2-dome", "Cy-stadium"),), n
        assert s.contacts.grounded == ("Cy-stadium",), n
        # they overlap (the dome rests in the stadium) and nothing else meets both: no
        # hair; the stadium's floor is lowered below the ground
        assert s.contacts.kept_apart == () and s.contacts.lowered == ("Cy-stadium",), n
        assert all(o.margin == 0.0 for o in s.obstacles)


@pytest.mark.parametrize("name", ["paper-fig10", "paper-fig13"])
def test_the_paper_examples_plan_as_without_the_seal(name: str) -> None:
    s = load_scenario(name)
    stadium = constant_spec("cylinder", "Cy-stadium", [3000, 100, 0], [500, 500, 250])
    bare = replace(s, obstacles=tuple(stadium if o.name == "Cy-stadium" else o
                                      for o in s.obstacles))
    # the only grid points the seal takes: h = 0 on the stadium's floor, the seam
    g = s.search_grid
    pts = g.points_on(*(np.arange(n) for n in g.shape)).reshape(-1, 3)
    taken = pts[s.world.points_free(pts) != bare.world.points_free(pts)]
    assert taken.size and np.all(taken[:, 2] == 0.0)
    assert np.all(np.hypot(taken[:, 0] - 3000, taken[:, 1] - 100) < 500)
    for weight in (s.search.weight, 1.0, 100.0):
        a = plan_search(s, Weighting(weight=weight))
        b = plan_search(bare, Weighting(weight=weight))
        assert a.status == b.status == "ok"
        assert np.array_equal(a.points, b.points) and np.array_equal(a.t, b.t)
        assert np.array_equal(a.v, b.v)
