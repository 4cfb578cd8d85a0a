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
# # A fleet over the city: 20 deliveries with separation
#
# The built-in fleet `city-deliveries` (made by `scripts/make_fleet.py` from a
# seed) sends 20 small multirotors from four depots near the corners of the
# built-in `city` to street intersections across it, departing over two
# minutes, at 50 ft among 2,506 buildings. Every pair must keep the aviation
# rule's separation: 100 ft apart horizontally **or** 50 ft apart vertically, at
# every instant (docs/fleet-format.md). `traj4d.plan_fleet` plans them one at a
# time in the fleet's order, each around the trajectories planned before it as
# moving obstacles, exactly. Here the paths are coarse (the A* search only,
# `refine=False`), which keeps the notebook to seconds; the refinement keeps
# the same separation but takes several seconds per vehicle in the city.

# %%
# %matplotlib inline
import json

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display
from matplotlib.collections import PolyCollection

from traj4d.fleet import fleet_to_json, load_fleet, plan_fleet, verify_fleet
from traj4d.fleet.record import fleet_from_json
from traj4d.plotting import obstacle_surface

fleet = load_fleet("city-deliveries")
display(Markdown(
    f"`{fleet.name}`: {len(fleet.vehicles)} vehicles over `{fleet.world.name}` "
    f"({len(fleet.world.obstacles):,} buildings), separation {fleet.lateral:g} ft lateral, "
    f"{fleet.vertical:g} ft vertical."))

# %% [markdown]
# ## Planning the fleet

# %%
result = plan_fleet(fleet, refine=False)
doc = fleet_to_json(result)
assert result.status == "ok", doc["message"]
problems = verify_fleet(fleet, fleet_from_json(json.loads(json.dumps(doc))))
assert problems == [], problems
losses = sum(p["loss_of_separation"] for p in doc["pairs"])
assert losses == 0
display(Markdown(
    f"Status **{result.status}**: {len(result.planned)} of {len(fleet.vehicles)} vehicles "
    f"planned in {result.seconds:.1f} s ({result.rounds} round); {len(doc['pairs'])} pairs "
    f"in the air together, {losses} losses of separation; `verify_fleet` finds no problem."))

# %% [markdown]
# Each vehicle: its depot and delivery, departure and arrival, the flight's
# length and cost, and its closest approach to any other vehicle as the ratio
# max(horizontal / 100 ft, vertical / 50 ft) at the worst instant (1 or more
# keeps separation).

# %%
closest: dict[str, float] = {}
for p in doc["pairs"]:
    for name in (p["a"], p["b"]):
        closest[name] = min(closest.get(name, np.inf), p["ratio"])
rows = ["| vehicle | from (x, y) | to (x, y) | departs s | arrives s | distance ft | cost "
        "| closest ratio |", "|---|---|---|---|---|---|---|---|"]
for v in fleet.vehicles:
    r = result.results[v.name]
    path, c = r.best, r.metrics["coarse"]
    s, g = v.scenario.start, v.scenario.goal
    rows.append(f"| {v.name} | ({s.x:g}, {s.y:g}) | ({g.x:g}, {g.y:g}) | {path.t[0]:.0f} | "
                f"{path.t[-1]:.0f} | {c['distance']:,.0f} | {c['cost']:,.0f} | "
                f"{closest.get(v.name, np.inf):.2f} |")
display(Markdown("\n".join(rows)))

# %% [markdown]
# The pairs that came closest (the exact table of `fleet_to_json`, all of its
# pairs in the air at the same time, closest first):

# %%
pairs = sorted(doc["pairs"], key=lambda p: p["ratio"])
rows = ["| a | b | at t s | horizontal ft | vertical ft | ratio | lost |",
        "|---|---|---|---|---|---|---|"]
for p in pairs[:12]:
    rows.append(f"| {p['a']} | {p['b']} | {p['time']:.1f} | {p['horizontal']:.0f} | "
                f"{p['vertical']:.0f} | {p['ratio']:.3f} | {p['loss_of_separation']} |")
display(Markdown("\n".join(rows) + f"\n\n({len(pairs) - 12} more pairs, all farther.)"))

# %% [markdown]
# ## Where they fly
#
# Top view: the buildings' footprints (darker the taller), every flight as a
# line of its own colour, and where each vehicle is at a few instants (one
# marker shape per instant; a vehicle not yet departed or already landed has
# none).

# %%
footprints, heights = [], []
for o in fleet.world.obstacles:
    surf = obstacle_surface(o)
    for poly in surf.footprint():
        footprints.append(poly)
        heights.append(float(surf.vertices[:, 2].max()))
fig, ax = plt.subplots(figsize=(10, 10))
coll = PolyCollection(footprints, array=np.minimum(heights, 800), cmap="Greys",
                      edgecolor="none", alpha=0.6)
coll.set_clim(-400, 1200)
ax.add_collection(coll)
colours = plt.get_cmap("tab20")
instants = [40.0, 100.0, 160.0]
shapes = ["o", "s", "D"]
for k, v in enumerate(fleet.vehicles):
    path = result.results[v.name].best
    ax.plot(path.x, path.y, color=colours(k % 20), lw=1.6, zorder=3)
    ax.plot(path.x[-1], path.y[-1], "*", color=colours(k % 20), ms=11, mec="k", zorder=5)
    for t, shape in zip(instants, shapes, strict=True):
        if path.t[0] <= t <= path.t[-1]:
            x, y, _ = path.position_at(np.array([t]))[0]
            ax.plot(x, y, shape, color=colours(k % 20), ms=8, mec="k", zorder=6)
depots = {(v.scenario.start.x, v.scenario.start.y) for v in fleet.vehicles}
ax.plot(*np.array(sorted(depots)).T, "k^", ms=13, label="depot", zorder=6)
for t, shape in zip(instants, shapes, strict=True):
    ax.plot([], [], shape, color="w", mec="k", ms=8, label=f"at t = {t:g} s")
ax.plot([], [], "*", color="w", mec="k", ms=11, label="delivery")
ax.set_aspect("equal")
ax.autoscale_view()
ax.set_xlabel("x east [ft]")
ax.set_ylabel("y north [ft]")
ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.07), ncol=5, fontsize=9)
ax.set_title(f"{fleet.name}: {len(fleet.vehicles)} vehicles, separation "
             f"{fleet.lateral:g} ft / {fleet.vertical:g} ft, planned in {result.seconds:.1f} s")
plt.show()

# %% [markdown]
# Where two flights cross, the one planned later passes the earlier one's
# position at that instant by 100 ft laterally or 50 ft in height, waits, or
# takes another street: the closest pairs above are those. `traj4d fleet
# city-deliveries --out f.json` plans the same fleet from the command line
# (with the refinement unless `--no-refine`), and `traj4d verify
# city-deliveries f.json` checks it independently.
