# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.8
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Through a city: 2,506 buildings
#
# The built-in scenario `city` is a procedural downtown made by
# `scripts/make_city.py` from a seed: cuboids of varied footprint and height and
# scaled building meshes from `meshes/` on a 38 x 38 street grid, taller toward the
# centre, many above the 400 ft ceiling of the search space. A small multirotor
# flies from one corner to the other at low altitude, keeping 30 ft (about 10 m)
# from every building, so the path must weave along the middle of the streets or
# climb over the low blocks. This notebook loads it, plans
# the coarse path (the A* search, W = 2) and shows where it goes and what it cost.

# %%
# %matplotlib inline
import time

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display
from matplotlib.collections import PolyCollection

import traj4d
from traj4d.plotting import obstacle_surface

t0 = time.perf_counter()
city = traj4d.load_scenario("city")
load_s = time.perf_counter() - t0
kinds: dict[str, int] = {}
for o in city.obstacles:
    kinds[o.kind] = kinds.get(o.kind, 0) + 1
display(Markdown(f"{len(city.obstacles):,} buildings ({kinds}); loaded, validated and its "
                 f"world built in {load_s:.2f} s."))

# %% [markdown]
# ## The search

# %%
t0 = time.perf_counter()
result = traj4d.plan(city, refine=False)
plan_s = time.perf_counter() - t0
m = result.metrics
c = m["coarse"]
assert result.status == "ok", result.message
assert traj4d.verify(city, result.coarse).ok
display(Markdown(
    f"Status **{result.status}**: {m['expansions']:,} expansions, search "
    f"{m['search_seconds']:.2f} s (the whole plan with its checks {plan_s:.2f} s). "
    f"Flight {c['time']:.0f} s over {c['distance']:,.0f} ft; the closest approach is "
    f"{c['clearance']:.1f} ft from `{c['clearance_obstacle']}` at t = "
    f"{c['clearance_time']:.0f} s."))

# %% [markdown]
# ## Where it goes
#
# Top view: the buildings' footprints, darker the taller they are, and the path
# coloured by its altitude.

# %%
footprints, heights = [], []
for o in city.obstacles:
    surf = obstacle_surface(o)
    for poly in surf.footprint():
        footprints.append(poly)
        heights.append(float(surf.vertices[:, 2].max()))
fig, ax = plt.subplots(figsize=(9, 9))
coll = PolyCollection(footprints, array=np.minimum(heights, 800), cmap="Greys",
                      edgecolor="none", alpha=0.9)
coll.set_clim(-400, 800)  # the lowest roofs still grey
ax.add_collection(coll)
path = result.coarse
line = ax.scatter(path.x, path.y, c=path.h, cmap="viridis", s=14, zorder=3)
ax.plot(path.x, path.y, color="tab:blue", lw=1, zorder=2)
ax.plot(*path.points[0, :2], "g^", ms=12, label="start")
ax.plot(*path.points[-1, :2], "y*", ms=16, mec="k", label="goal")
ax.set_aspect("equal")
ax.autoscale_view()
ax.set_xlabel("x east [ft]")
ax.set_ylabel("y north [ft]")
fig.colorbar(line, ax=ax, shrink=0.6, label="path altitude [ft]")
ax.legend(loc="upper left")
ax.set_title(f"city: {len(city.obstacles):,} buildings, search {m['search_seconds']:.2f} s")
plt.show()

# %% [markdown]
# The path keeps to the streets at 50 ft where it can, at least 30 ft from the
# buildings, and climbs over low blocks where a street ends. The refinement
# (`traj4d.plan(city)`, left out here for time) smooths it within a trust region
# around this path, pairing only the buildings that can bind there
# (docs/architecture.md, "Refining in large worlds").
