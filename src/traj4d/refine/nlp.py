"""The smoothing NLP: a CasADi Opti problem warm-started from the coarse A* path.

Model (paper section III, eq. 1, 37)
------------------------------------
A point mass with the paper's state ``(x, y, h, V, psi, gamma)``: speed ``V``,
heading ``psi`` clockwise from north and flight-path angle ``gamma``::

    dx/dt = V cos(gamma) sin(psi),  dy/dt = V cos(gamma) cos(psi),  dh/dt = V sin(gamma)
    dV/dt = a

Transcription: multiple shooting with *exact* integration over ``N`` uniform
intervals ``dt = t_f / N`` (``t_f`` free). The controls are held over each
interval: the acceleration ``a_k`` and the direction ``(psi_k, gamma_k)``; the
heading changes only at the nodes, at the yaw rate ``(psi_k - psi_{k-1}) / tau``
with ``tau`` the time of the first output sample interval after the node. Exact
integration of that zero-order hold gives, per interval ``k``::

    V_{k+1} = V_k + a_k dt
    p_{k+1} = p_k + dt (V_k + V_{k+1}) / 2 * u(psi_k, gamma_k)

which is precisely the straight, constant-acceleration segment of
docs/result-format.md (``t[k+1] - t[k] = 2 |dp| / (v_k + v_{k+1})``). So the solver's
model and the verifier's model are the same one; nothing is lost in translation
except IPOPT's residuals. Each interval is later cut into output samples at most
1 s apart (:class:`.Pieces`: normally a first piece of exactly 1 s, then equal
pieces; intervals are kept >= 1.5 s long so this holds), and every limit is
imposed on exactly the discrete quantities the verifier measures on those
samples (:mod:`.limits`), tightened by a relative :attr:`NlpOptions.limit_margin`
(default 2e-5, well inside the verifier's 1e-4).

Objective (eq. 1): ``kd * sum_k dt (V_k + V_{k+1}) / 2 + kt * t_f``; the first
term is the integral of ``V dt`` (exact for a speed linear in time).

Boundary conditions: the start's position and speed, and, for a start that has
them (a replanned one, :class:`traj4d.state.State`), its heading and path angle
as ``psi_0`` and ``gamma_0``: the direction of the first interval is the
direction the vehicle flies at the start. The goal's position, and speed when
given.

Clock: the NLP's time runs from 0 at the start (:mod:`.clock`): for a start at
``t0`` it sees every obstacle as it is at ``t0 + t`` and the horizon left, and
its samples are put back on the scenario's clock.

Obstacles: a separating plane per (segment, obstacle) pair near the path
(:mod:`.keepout`, support functions in :mod:`.shapes`); other vehicles: one per
(segment, vehicle) pair near in space and time, the vehicle a point flown by the
flight law (:mod:`.traffic`). Initial guess: the
coarse path resampled at the nodes (:mod:`.warm`). Scaling: lengths in units of
the coarse path length ``L``, speeds in ``V_ref``, times in ``L / V_ref``,
positions relative to the start.

The modules of the problem
--------------------------
``clock``   the scenario from the start's instant;
``pieces``  output sampling (:class:`.Pieces`, node counts, samples from nodes);
``warm``    the initial guess; ``limits`` eq. 37 and the space; ``field`` the
speed-field surrogate; ``shapes`` obstacle supports; ``keepout`` the planes;
``traffic`` other vehicles as moving points with planes of their own;
this module the problem itself, in labelled sections, and its solution.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import casadi as ca
import numpy as np

from ..geometry.traffic import OtherVehicle
from ..scenario import Scenario
from ..trajectory import Trajectory
from .clock import from_zero, on_start_clock
from .keepout import add_separating_planes
from .limits import add_limits
from .pieces import Pieces, choose_pieces
from .traffic import add_vehicle_planes
from .warm import set_initial_guess, warm_start


@dataclass(frozen=True, slots=True)
class NlpOptions:
    """Size and tolerances of one NLP.

    ``margin``: clearance from every obstacle in length units (plus
    ``moving_margin_time`` seconds of a moving obstacle's top speed).
    ``neighbourhood``: pair selection radius as a fraction of the reference
    length, ``index_window`` the widening of each obstacle's segment range as a
    fraction of ``nodes``; ``neighbourhood=None`` pairs every segment with every
    obstacle. ``max_pairs``: the most (segment, obstacle) pairs one NLP may hold
    (CasADi's memory grows with them; a city needs this bound, PairBudgetError).
    ``trust_radius`` (a fraction of the reference length, or None): keep each node
    within it of its warm-start node and pair exactly the obstacles that can bind
    there (:mod:`.corridor`), instead of the neighbourhood.
    """

    nodes: int = 50
    margin: float = 0.5
    moving_margin_time: float = 0.25
    limit_margin: float = 2e-5
    neighbourhood: float | None = 0.08
    index_window: float = 0.1
    max_pairs: int = 4000
    trust_radius: float | None = None
    max_iter: int = 400
    max_cpu_time: float = 10.0
    tol: float = 1e-8
    field_smoothing: float = 1e-3
    field_shape: str = "shift"
    ipopt: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        if self.nodes < 2:
            raise ValueError(f"nodes must be >= 2, got {self.nodes}")
        if self.margin < 0:
            raise ValueError(f"margin must be >= 0, got {self.margin}")
        if self.max_iter < 0:
            raise ValueError(f"max_iter must be >= 0, got {self.max_iter}")


@dataclass(frozen=True)
class NlpSolution:
    """The solver's answer in world units (also when it did not converge)."""

    success: bool
    status: str  # IPOPT's return status
    iterations: int
    solve_seconds: float  # IPOPT wall time
    build_seconds: float  # building the problem and the solver
    t_f: float
    points: np.ndarray  # (N+1, 3) node positions
    speeds: np.ndarray  # (N+1,)
    pieces: Pieces  # how to cut each interval into output samples
    pairs: int  # (segment, obstacle or other vehicle) separating planes


class RefineNLP:
    """The Opti problem of one refinement attempt; build once, :meth:`solve` once.

    Its attributes are the problem under construction that :mod:`.limits`,
    :mod:`.keepout` and :mod:`.warm` add to: ``opti``, the variables ``P``, ``Vn``,
    ``psi``, ``gam``, ``acc``, ``Tf``, the expressions ``dt``, ``vbar``, the scaling
    ``L``, ``V``, ``T``, ``A``, ``start``, ``goal``, ``warm``, ``pieces``;
    ``scenario`` is the scenario on the NLP's clock (:func:`.clock.on_start_clock`)
    and ``t0`` the start's time on the scenario's own.
    """

    def __init__(
        self,
        scenario: Scenario,
        coarse: Trajectory,
        options: NlpOptions,
        select_from: tuple[Trajectory, ...] = (),
        others: Sequence[OtherVehicle] = (),
    ) -> None:
        """``coarse``: the warm start (the coarse path, or an earlier solution).
        ``select_from``: more trajectories whose neighbourhoods also get
        separating planes (e.g. the coarse path when warm-starting from a solution
        that collided). ``others``: other vehicles to keep their separation from
        (:mod:`.traffic`)."""
        t_build = time.perf_counter()
        self.t0 = scenario.start.t
        self.scenario = scenario = on_start_clock(scenario)
        coarse, select_from = from_zero(coarse), tuple(from_zero(q) for q in select_from)
        self.options = options
        self.N = N = options.nodes
        veh = scenario.vehicle
        st, gl = scenario.start, scenario.goal
        self.start = np.array([st.x, st.y, st.h], float)
        self.goal = np.array([gl.x, gl.y, gl.h], float)
        self.warm = warm_start(scenario, coarse, N)

        # -- scaling --------------------------------------------------------------
        straight = float(np.linalg.norm(self.goal - self.start))
        self.L = max(coarse.distance, straight, 1.0)
        self.V = max(float(np.max(coarse.v)) if len(coarse) else 0.0, abs(st.v), 1.0)
        self.T = self.L / self.V  # time unit
        self.A = self.V / self.T  # acceleration unit
        fields = not (veh.v_min.is_constant and veh.v_max.is_constant)
        self.pieces = replace(choose_pieces(self.warm.t_f, N, scenario.grid.horizon, fields),
                              start=self.t0)

        opti = self.opti = ca.Opti()

        # -- variables ------------------------------------------------------------
        P = self.P = opti.variable(3, N + 1)  # positions (x - start) / L
        Vn = self.Vn = opti.variable(1, N + 1)  # speeds / V_ref
        psi = self.psi = opti.variable(1, N)  # heading of segment k, rad
        gam = self.gam = opti.variable(1, N)  # flight-path angle of segment k, rad
        acc = self.acc = opti.variable(1, N)  # acceleration / A_ref
        Tf = self.Tf = opti.variable()  # final time / T_ref
        dt = self.dt = Tf / N
        vbar = self.vbar = (Vn[:-1] + Vn[1:]) / 2  # mean speed of each segment

        # -- objective (eq. 1) ----------------------------------------------------
        kd, kt = scenario.cost.kd, scenario.cost.kt
        distance = ca.sum2(dt * vbar)  # integral of V dt, in L
        cost_ref = max(kd * self.L + kt * self.T * (self.warm.t_f / self.T), 1e-9)
        opti.minimize((kd * self.L * distance + kt * self.T * Tf) / cost_ref)

        # -- dynamics: exact integration of the zero-order hold -------------------
        u = ca.vertcat(ca.cos(gam) * ca.sin(psi), ca.cos(gam) * ca.cos(psi), ca.sin(gam))
        opti.subject_to(P[:, 1:] - P[:, :-1] == ca.repmat(dt * vbar, 3, 1) * u)
        opti.subject_to(Vn[1:] - Vn[:-1] == acc * dt)

        # -- limits (eq. 37), on the verifier's discrete quantities; the space ------
        add_limits(self, 1.0 - options.limit_margin)

        # -- obstacles and other vehicles: separating planes per (segment, either) --
        self.trust_radius: float | None = None  # length units; set with the planes
        self.pairs = add_separating_planes(self, (coarse, *select_from))
        self.pairs += add_vehicle_planes(self, others, (coarse, *select_from))

        # -- boundary conditions ---------------------------------------------------
        opti.subject_to(P[:, 0] == 0)
        opti.subject_to(Vn[0] == st.v / self.V)
        opti.subject_to(P[:, N] == (self.goal - self.start) / self.L)
        if gl.v is not None:
            opti.subject_to(Vn[N] == gl.v / self.V)
        if st.heading is not None:  # the turn of 360 degrees nearest the warm start's
            psi0 = math.radians(st.heading)
            psi0 += 2 * math.pi * round((float(self.warm.headings[0]) - psi0) / (2 * math.pi))
            opti.subject_to(psi[0] == psi0)
        if st.path_angle is not None:
            opti.subject_to(gam[0] == math.radians(st.path_angle))

        # -- initial guess ---------------------------------------------------------
        set_initial_guess(self)

        # -- solver ----------------------------------------------------------------
        self._ipopt = {
            "print_level": 0,
            "sb": "yes",
            "max_iter": int(options.max_iter),
            "tol": options.tol,
            "mu_strategy": "adaptive",
            # speed fields: keep the warm start's slacks (IPOPT's default push of
            # 1e-2 off the bounds costs 2-3x the iterations on the paper's fields)
            **({"bound_push": 1e-8, "bound_frac": 1e-8} if fields else {}),
            **dict(options.ipopt),
        }
        self.limit_seconds(options.max_cpu_time)
        self.build_seconds = time.perf_counter() - t_build

    def limit_seconds(self, seconds: float) -> None:
        """Cap IPOPT at ``seconds`` (wall clock, and CPU): set when the problem is built,
        and again once it is, so that the caller can give it what the build left."""
        cap = float(max(seconds, 1e-3))
        # the budget is wall-clock time: on a loaded machine a CPU-time cap alone let a
        # solve run past the plan's time limit
        self.opti.solver("ipopt", {"expand": True, "print_time": False, "error_on_fail": False},
                         {**self._ipopt, "max_cpu_time": cap, "max_wall_time": cap})

    def solve(self) -> NlpSolution:
        """Run IPOPT (capped by the options) and read the node solution back."""
        opti = self.opti
        t0 = time.perf_counter()
        try:
            opti.solve_limited()
            stats = dict(opti.stats())
            value = opti.value
        except RuntimeError as exc:  # evaluation errors and the like
            stats = {"return_status": _failure_status(str(exc)), "success": False}
            try:
                stats["iter_count"] = int(opti.stats().get("iter_count", 0))
            except RuntimeError:
                pass
            value = opti.debug.value
            try:
                value(self.Tf)
            except RuntimeError:  # the solver never ran (e.g. it could not be built):
                return self._unsolved(stats, time.perf_counter() - t0)  # a failed attempt
        seconds = time.perf_counter() - t0
        return NlpSolution(
            success=bool(stats.get("success", False)),
            status=str(stats.get("return_status", "unknown")),
            iterations=int(stats.get("iter_count", 0)),
            solve_seconds=seconds,
            build_seconds=self.build_seconds,
            t_f=float(value(self.Tf)) * self.T,
            points=np.asarray(value(self.P), float).reshape(3, -1).T * self.L + self.start,
            speeds=np.asarray(value(self.Vn), float).ravel() * self.V,
            pieces=self.pieces,
            pairs=self.pairs,
        )


    def _unsolved(self, stats: dict, seconds: float) -> NlpSolution:
        """A failed attempt that holds the warm start (the solver left no iterate)."""
        return NlpSolution(success=False, status=str(stats["return_status"]), iterations=0,
                           solve_seconds=seconds, build_seconds=self.build_seconds,
                           t_f=float(self.warm.t_f), points=np.asarray(self.warm.points, float),
                           speeds=np.asarray(self.warm.speeds, float), pieces=self.pieces,
                           pairs=self.pairs)


def _failure_status(message: str) -> str:
    """What a failed solve's exception says: IPOPT's return status when it names one
    (CasADi's first line names only where it asserted), else that first line."""
    found = re.search(r"return_status is '(\w+)'", message)
    if found:
        return found.group(1)
    return "error: " + (message.splitlines() or [""])[0]


def solve_nlp(
    scenario: Scenario,
    coarse: Trajectory,
    options: NlpOptions | None = None,
    select_from: tuple[Trajectory, ...] = (),
    others: Sequence[OtherVehicle] = (),
) -> NlpSolution:
    """Build and solve one refinement NLP (see the module docstring)."""
    return RefineNLP(scenario, coarse, options or NlpOptions(), select_from, others).solve()
