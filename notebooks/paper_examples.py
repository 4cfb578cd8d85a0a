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
# # The paper's five examples, coarse and refined
#
# Section VII of the paper plans five flights across the same 10 000 x 2 500 x
# 2 500 ft space, from (0, 0, 250 ft) to (10 000, 0, 250 ft):
#
# | example | what changes |
# | --- | --- |
# | Fig. 10 | six stationary obstacles: four ellipsoids, a cuboid, a cylinder |
# | Fig. 11 | E3 replaced by one smaller than a grid cell; the cuboid turned by 45 deg |
# | Fig. 12 | Fig. 10, the cuboid turned by 45 deg, a 300 ft sphere moving north |
# | Fig. 13 | v_max grows toward the sides; the cost weights time (kd 0.01, kt 0.9) |
# | Fig. 14 | the same speed field; the cost weights distance (kd 0.9, kt 0.01) |
#
# Section IV of the paper proposes a **two-step** procedure: a discrete search
# (A* on a 4-D grid of x, y, altitude and time) gives a *coarse* optimal
# trajectory that is safe and flyable by construction, and a continuous
# optimization then smooths it. traj4d does both: `traj4d.plan` runs the A*
# search, checks its path with the exact verifier, and (with `refine=True`)
# hands it to a CasADi/IPOPT problem whose solution is verified again. This
# notebook plans each example at its scenario's own search weight W, verifies
# both trajectories, and compares them.

# %%
# %matplotlib inline
import time

from IPython.display import Markdown, display

import traj4d
from traj4d import verify
from traj4d.plotting import plot_result

EXAMPLES = ["paper-fig10", "paper-fig11", "paper-fig12", "paper-fig13", "paper-fig14"]
# the flight times the paper reports (section VII), for reference only: the
# paper's grid search ran without a smoothing stage on a 2000-era workstation
PAPER_FLIGHT_TIME = {
    "paper-fig10": 134.0,
    "paper-fig11": 125.0,
    "paper-fig12": 133.0,
    "paper-fig13": 124.0,
    "paper-fig14": 145.0,
}
# fig13 and fig14 search at W = 1 (plain A*), which takes tens of seconds
TIME_LIMIT = 180.0

# %% [markdown]
# ## Plan and verify
#
# Each scenario is planned once with refinement. `traj4d.verify` is the
# project's independent checker (obstacles at the right times, the search space,
# speed, acceleration, climb rate, turn and path-angle limits); both the coarse
# and the refined trajectory must pass it.

# %%
scenarios = {}
results = {}
checks = {}
for name in EXAMPLES:
    scenario = traj4d.load_scenario(name)
    t0 = time.perf_counter()
    result = traj4d.plan(scenario, refine=True, time_limit=TIME_LIMIT)
    wall = time.perf_counter() - t0
    assert result, f"{name}: {result.status}: {result.message}"
    coarse_check = verify(scenario, result.coarse, kind="coarse")
    refined_check = verify(scenario, result.refined, kind="refined")
    assert coarse_check.ok, coarse_check.violations
    assert refined_check.ok, refined_check.violations
    scenarios[name], results[name] = scenario, result
    checks[name] = (coarse_check, refined_check)
    print(
        f"{name}: W = {result.metrics['weight']:g}, {result.metrics['expansions']} expansions, "
        f"planned in {wall:.1f} s; coarse and refined verified; {result.message}"
    )

# %% [markdown]
# ## Coarse against refined
#
# Distances in ft, times in s, cost J = kd * distance + kt * time (eq. 54's
# path cost, with each scenario's kd and kt). *Saving* is how much lower the
# refined cost is than the coarse one. The last column is the flight time the
# paper reports for its (coarse) trajectory.


# %%
def fmt(x, digits=1):
    return f"{x:,.{digits}f}"


rows = [
    "| example | W | distance coarse | distance refined | time coarse | time refined "
    "| cost coarse | cost refined | saving | search [s] | refine [s] | paper's time |",
    "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
]
for name in EXAMPLES:
    m = results[name].metrics
    c, r = m["coarse"], m["refined"]
    saving = c["cost"] - r["cost"]
    rows.append(
        f"| {name} | {m['weight']:g} | {fmt(c['distance'], 0)} | {fmt(r['distance'], 0)} "
        f"| {fmt(c['time'])} | {fmt(r['time'])} | {fmt(c['cost'])} | {fmt(r['cost'])} "
        f"| {fmt(saving)} ({100 * saving / c['cost']:.1f} %) "
        f"| {m['search_seconds']:.2f} | {m['refine_seconds']:.2f} "
        f"| {PAPER_FLIGHT_TIME[name]:g} |"
    )
table = "\n".join(rows)
display(Markdown(table))

# %% [markdown]
# The smoothing stage starts from the coarse path. The coarse path is bound to
# the grid (about 333 ft along the track, 83 ft across it and in altitude, and
# whole seconds), so it zig-zags between grid points and changes speed in
# steps; the refined one straightens those corners and flies closer to the
# speed limit, which is where most of the saving in flight time comes from.
# (Should a refined cost ever come out higher than the coarse one, the solver
# statistics say so: `refine_preferred` is then `"coarse"`.)
#
# The solver's own account of each refinement:

# %%
for name in EXAMPLES:
    m = results[name].metrics
    print(
        f"{name}: IPOPT {m.get('refine_ipopt_status')}, {m.get('refine_iterations')} iterations, "
        f"{m.get('refine_attempts')} attempt(s), {m.get('refine_seconds', 0.0):.2f} s, "
        f"preferred: {m.get('refine_preferred')}"
    )

# %% [markdown]
# ## The figures
#
# Each figure has four panels, in the style of the paper's Fig. 10-14: a 3-D
# view, a top view (x east, y north), altitude against time and speed against
# time. The coarse A* path is drawn dashed with its grid points marked, the
# refined one as a solid red line; the dotted rectangle is the search space.
#
# ### Fig. 10: six stationary obstacles
#
# The greedy search (W = 100) heads for the goal and steps aside, or up, only
# where an obstacle is in the way, so the coarse path weaves between grid
# points. The refined trajectory is free of the grid: it may fly over an
# obstacle the coarse path went around when a climb of a few hundred feet
# (at most 20 ft/s) costs less than the detour, and it flies at the speed
# limit once it has accelerated (0.1 g) from its initial 60 ft/s.

# %%
display(plot_result(results["paper-fig10"], scenarios["paper-fig10"]))

# %% [markdown]
# ### Fig. 11: an obstacle smaller than a grid cell
#
# The small ellipsoid E3' (50 ft semi-axes) is smaller than the grid spacing,
# yet neither trajectory passes through it: the search checks every *segment*
# between grid points against the exact obstacle shapes, not only the grid
# points.

# %%
display(plot_result(results["paper-fig11"], scenarios["paper-fig11"]))

# %% [markdown]
# ### Fig. 12: a moving obstacle
#
# The mover is drawn at four times, each beside the vehicle's position at the
# same time (coloured markers in the top view). See `moving_obstacle.ipynb` for
# a closer look at how the vehicle and the mover pass each other.

# %%
display(plot_result(results["paper-fig12"], scenarios["paper-fig12"]))

# %% [markdown]
# ### Fig. 13 and Fig. 14: the time/distance trade-off
#
# Here the maximum speed is 100 ft/s on the centre line and grows toward the
# sides of the space (eq. 80). With the cost weighting **time** (Fig. 13,
# kd = 0.01, kt = 0.9) it pays to leave the centre line, where the vehicle may
# fly faster: the trajectory is *longer but quicker*. With the cost weighting
# **distance** (Fig. 14, kd = 0.9, kt = 0.01) the vehicle stays close to the
# straight line and accepts the lower speed limit there: *shorter but slower*.
# Both are searched with W = 1 (plain A*), because a greedy search (large W)
# follows the heuristic and hides the difference.

# %%
display(plot_result(results["paper-fig13"], scenarios["paper-fig13"]))

# %%
display(plot_result(results["paper-fig14"], scenarios["paper-fig14"]))

# %% [markdown]
# The trade-off in numbers: the largest distance from the centre line, the
# mean speed, and the flight's distance and time, for each weighting and each
# stage.

# %%
rows = [
    "| example | stage | max abs(y) [ft] | mean speed [ft/s] | distance [ft] | time [s] |",
    "| --- | --- | ---: | ---: | ---: | ---: |",
]
for name in ("paper-fig13", "paper-fig14"):
    for stage in ("coarse", "refined"):
        traj = getattr(results[name], stage)
        m = results[name].metrics[stage]
        rows.append(
            f"| {name} | {stage} | {abs(traj.y).max():,.0f} | {m['distance'] / m['time']:.1f} "
            f"| {m['distance']:,.0f} | {m['time']:.1f} |"
        )
display(Markdown("\n".join(rows)))

fast, short = results["paper-fig13"].metrics, results["paper-fig14"].metrics
for stage in ("coarse", "refined"):
    quicker = fast[stage]["time"] < short[stage]["time"]
    longer = fast[stage]["distance"] > short[stage]["distance"]
    verdict = "as in the paper" if quicker and longer else "UNLIKE the paper"
    print(
        f"{stage}: time-weighted flies {fast[stage]['time']:.1f} s over "
        f"{fast[stage]['distance']:,.0f} ft, distance-weighted {short[stage]['time']:.1f} s "
        f"over {short[stage]['distance']:,.0f} ft ({verdict}: the paper reports 124 s "
        f"against 145 s, the time-weighted path the longer one)"
    )
