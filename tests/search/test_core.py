"""The compiled loop's protocol (codes, registers, table layouts) and its numba cache."""

from __future__ import annotations

import ast
import importlib
import os
import pkgutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from numba.core.registry import CPUDispatcher

import traj4d.search
import traj4d.search.session as session
from traj4d.options import StopCondition
from traj4d.scenario import load_scenario
from traj4d.search import core
from traj4d.search.astar import Search, Weighting
from traj4d.search.session import _Tables

from .conftest import tiny


def _search_modules():
    for info in pkgutil.iter_modules(traj4d.search.__path__):
        yield importlib.import_module(f"traj4d.search.{info.name}")


def test_every_compiled_function_of_the_search_is_defined_in_core():
    # numba keys a cached function on its own file: a kernel elsewhere, compiled
    # into the loop, would leave a cached loop current after an edit of that file
    defined_elsewhere = set()
    for module in _search_modules():
        for name, obj in vars(module).items():
            if isinstance(obj, CPUDispatcher) and obj.py_func.__module__ != core.__name__:
                defined_elsewhere.add(f"{obj.py_func.__module__}.{name}")
    assert not defined_elsewhere
    kernels = [o for o in vars(core).values() if isinstance(o, CPUDispatcher)]
    assert {k.__name__ for k in kernels} >= {"run", "state_successors", "time_to_go_one",
                                             "bounded_to_goal", "bounded_run"}


def test_the_compiled_code_reads_no_global_of_another_traj4d_module():
    # numba freezes a global into the machine code; one imported from another file
    # of the project would not retire the cache when that file changes
    tree = ast.parse(Path(core.__file__).read_text())
    imported = [
        node.module or "." for node in ast.walk(tree)
        if isinstance(node, ast.ImportFrom) and (node.level > 0 or
                                                  (node.module or "").startswith("traj4d"))
    ] + [
        alias.name for node in ast.walk(tree) if isinstance(node, ast.Import)
        for alias in node.names if alias.name.startswith("traj4d")
    ]
    assert imported == []


def test_numba_retires_a_cached_kernel_when_its_file_changes(tmp_path):
    # what the search relies on instead of a digest of its sources: an edit of the
    # one file also retires a cached caller of an edited callee in the same file
    (tmp_path / "kern.py").write_text(textwrap.dedent("""
        from numba import njit
        K = 1
        @njit(cache=True)
        def inner():
            return K
        @njit(cache=True)
        def outer():
            return inner() + 0
    """))
    script = "import kern; print(kern.outer(), sum(kern.outer.stats.cache_hits.values()))"
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    env.pop("NUMBA_CACHE_DIR", None)
    env.pop("NUMBA_DISABLE_JIT", None)

    def call() -> tuple[int, int]:
        out = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, env=env,
                             capture_output=True, text=True, check=True).stdout.split()
        return int(out[0]), int(out[1])

    assert call() == (1, 0)  # compiled and cached
    assert call() == (1, 1)  # loaded from the cache
    src = (tmp_path / "kern.py").read_text().replace("K = 1", "K = 20")
    (tmp_path / "kern.py").write_text(src)
    assert call() == (20, 0)  # the edit retired the cache: compiled again


@pytest.mark.parametrize("enum", [core.Code, core.Reg, core.Par, core.Limit, core.Arrival,
                                  core.BoundedCode, core.BoundedReg])
def test_the_protocol_enums_number_their_slots_from_zero(enum):
    # registers, numbers and limits index arrays of len(enum)
    assert sorted(m.value for m in enum) == list(range(len(enum)))


def test_tables_are_allocated_with_their_declared_dtypes_and_fills():
    recs = core.allocate(core.Records, 5)
    assert recs.g.dtype == np.float64 and recs.flags.dtype == np.uint8
    assert recs.cell.dtype == np.int32 and (recs.dom_next == -1).all()
    assert recs.heading.dtype == np.int16  # narrow: the records are the memory at scale
    assert sum(c.dtype.itemsize for c in recs) == 55
    assert (recs.order == 0).all() and all(c.size == 5 for c in recs)
    buf = core.allocate(core.Buffer, 3, filled=False)
    assert buf.free.dtype == np.bool_ and buf.replaced.dtype == np.int64
    # the buffer's first fields are the moves state_successors writes
    assert buf._fields[: len(core.Moves._fields)] == core.Moves._fields


def test_the_heap_pops_in_f_then_insertion_order():
    heap = core.allocate(core.Heap, 16)
    rng = np.random.default_rng(3)
    fs = rng.integers(0, 4, 12).astype(float)  # many ties
    n = 0
    for seq, f in enumerate(fs):
        n = core.heap_push(heap, n, f, seq, seq)
    # a run of one entry each: consuming the top pops it
    runs = core.Runs(pos=np.arange(16), end=np.arange(16) + 1, base=np.zeros(16, np.int64))
    popped = []
    while n:
        popped.append((heap.f[0], heap.seq[0]))
        n = core._consume(heap, n, runs, np.zeros(32))
    assert popped == sorted(zip(fs.tolist(), range(fs.size), strict=True))


def test_the_loop_returns_named_codes_and_grows_its_tables(monkeypatch):

    monkeypatch.setattr(session, "INITIAL_CAPACITY", 1)  # every table grows
    seen = []
    real_entry_point = core.entry_point

    def spying(dispatcher, args):
        loop = real_entry_point(dispatcher, args)

        def spy(*call_args):
            code = loop(*call_args)
            seen.append(code)
            return code
        return spy

    monkeypatch.setattr(core, "entry_point", spying)
    out = Search(load_scenario(tiny())).run(Weighting(weight=1.0))
    assert out.status == "ok"
    assert all(isinstance(c, core.Code) for c in seen)
    assert core.Code.GROW in seen and seen[-1] is core.Code.GOAL


def test_tables_grow_keep_what_was_written():
    tables = _Tables(n_cells=10, nt=4, buffer=8)
    tables.recs.g[:3] = [1.0, 2.0, 3.0]
    size = tables.recs.g.size
    reg = tables.reg
    reg[core.Reg.NREC], reg[core.Reg.NBUF] = size, 5
    reg[core.Reg.NROWS] = tables.store.slots.shape[0]
    tables.store.slots[0, 1] = 7
    rows = tables.store.slots.shape[0]
    tables.grow()
    assert isinstance(tables.recs, core.Records) and tables.recs.g.size >= size + 5
    assert tables.recs.g[:3].tolist() == [1.0, 2.0, 3.0]
    assert isinstance(tables.store, core.Store) and tables.store.slots[0, 1] == 7
    assert tables.store.slots.shape[0] == 2 * rows


def _dominance_records(keys):
    recs = core.allocate(core.Records, len(keys))
    for i, (c, o, vs) in enumerate(keys):
        recs.cell[i], recs.heading[i], recs.v[i] = c, o, vs
    return recs


def test_the_dominance_table_finds_each_key_and_only_it():
    rng = np.random.default_rng(3)
    cells, offsets = rng.integers(0, 5, 300), rng.integers(-1, 4, 300)
    speeds = rng.choice([0.0, 60.0, 60.5], 300)
    keys = [(int(c), int(o), float(vs)) for c, o, vs in zip(cells, offsets, speeds, strict=True)]
    recs = _dominance_records(keys)
    table = np.full(1024, -1, np.int32)
    for i, (c, o, vs) in enumerate(keys):
        slot = core.dom_slot(table, recs.cell, recs.heading, recs.v, c, o, vs)
        e = table[slot]
        if e >= 0:  # the chain of this key already
            assert (recs.cell[e], recs.heading[e], recs.v[e]) == (c, o, vs)
        else:  # a new key: no earlier record has it
            assert (c, o, vs) not in keys[:i]
        recs.dom_next[i], table[slot] = e, i
    distinct = set(keys)
    assert int((table >= 0).sum()) == len(distinct)
    # a bigger table holds the same chains, each found from its key
    bigger = core.dom_rehash(table, 4096, recs.cell, recs.heading, recs.v)
    assert sorted(bigger[bigger >= 0].tolist()) == sorted(table[table >= 0].tolist())
    for c, o, vs in distinct:
        e = bigger[core.dom_slot(bigger, recs.cell, recs.heading, recs.v, c, o, vs)]
        chain = []
        while e >= 0:
            chain.append(e)
            e = recs.dom_next[e]
        assert sorted(chain) == [i for i, k in enumerate(keys) if k == (c, o, vs)]


def test_the_dominance_table_doubles_before_it_is_half_full():
    tables = _Tables(n_cells=10, nt=4, buffer=8)
    size = tables.store.dom_table.size
    tables.reg[core.Reg.DOM_KEYS] = size // 2
    tables.grow()
    assert tables.store.dom_table.size == 2 * size


def test_the_entry_point_is_the_machine_code_of_the_one_specialization():
    loop = core.entry_point(core.heap_push, core.HEAP_PUSH_TYPES)
    assert len(core.heap_push.overloads) == 1  # the types the search passes
    heap = core.allocate(core.Heap, 4)
    assert loop(heap, 0, 2.0, 0, 0) == 1
    assert loop(heap, 1, 1.0, 1, 5) == 2
    assert (heap.f[0], heap.seq[0], heap.run[0]) == (1.0, 1, 5)  # the smaller f on top


def test_an_entry_point_is_looked_up_once_per_argument_types():
    import numpy as np

    from traj4d.search import core

    a = np.zeros(4)
    key = core._type_key((a, (a, a)))
    assert key == core._type_key((np.ones(4), (np.ones(9), np.zeros(2))))
    # what numba's array type depends on changes the key
    assert key != core._type_key((np.zeros(4, np.int64), (a, a)))
    assert key != core._type_key((np.zeros((2, 2)), (a, a)))
    assert key != core._type_key((np.zeros(8)[::2], (a, a)))
    frozen = np.zeros(4)
    frozen.flags.writeable = False
    assert key != core._type_key((frozen, (a, a)))


def test_the_bounded_search_compiles_one_specialization_of_each_kernel():
    # the bounded search (bounded.py) shares the heap's push with the loop, with the
    # same types, and calls its own kernels with one set of types each
    from traj4d.search.bounded import settle

    search = Search(load_scenario(tiny()))
    search.ready()
    out = settle(search, Weighting(1.0), StopCondition(time_limit=60).start())
    assert out is not None and out.status == "ok"
    assert out.stats["bounded_expansions"] > 0
    for kernel in (core.bounded_to_goal, core.bounded_run, core.heap_push):
        assert len(kernel.overloads) == 1, kernel.__name__


@pytest.mark.parametrize("name", ["paper-fig13", "paper-fig14"])  # a speed field; constant
def test_a_proof_skips_an_offset_only_when_each_of_its_successors_would_be(name):
    # the pre-filter of a proof's expansions against the test each successor meets:
    # g + kd L + kt tau + (the larger of kd d and the relaxed bound) below the incumbent
    search = Search(load_scenario(name))
    search.ready()
    gen = search.gen
    rule, limits = gen.rule, gen.limits
    kd, kt = search.scenario.cost.kd, search.scenario.cost.kt
    goal_dist = gen.goal_distance_at
    rng = np.random.default_rng(5)
    relaxed = goal_dist * kd * rng.uniform(1.0, 1.2, goal_dist.size)
    skipped = kept = 0
    for _ in range(40):
        cell = int(rng.integers(goal_dist.size))
        heading = int(rng.integers(-1, gen.heading.size))
        vc, g0 = float(rng.uniform(0, 300)), float(rng.uniform(0, 50))
        succ = gen.expand(cell, 0, vc, heading, 0.0)
        if succ.offset.size == 0:
            continue
        for use_relaxed in (False, True):
            h = kd * goal_dist[succ.target]
            if use_relaxed:
                h = np.maximum(h, relaxed[succ.target])
            value = g0 + kd * succ.step_length + kt * succ.step_time + h
            incumbent = float(np.median(value))
            offs = gen.window(heading)
            # a tenth of the offsets are no moves: left out, and not counted as pruned
            status = (rng.random(gen.heading.size) > 0.1).astype(np.int8)
            moves = int(status[offs].sum())
            reg = np.zeros(core.N_REG, np.int64)
            hopeful = core._hopeful_offsets(
                offs, status, cell, g0, vc, rule, limits, goal_dist,
                relaxed if use_relaxed else np.zeros(0), use_relaxed, kd, kt, incumbent, reg)
            needed = {o for o in succ.offset[value < incumbent].tolist() if status[o] == 1}
            assert needed <= set(hopeful.tolist())
            assert (status[hopeful] == 1).all()
            assert reg[core.Reg.PRUNED] == moves - hopeful.size
            skipped += moves - hopeful.size
            kept += len(needed)
    assert skipped > 0 and kept > 0


@pytest.mark.parametrize("moving", [False, True])
def test_a_start_between_grid_points_fills_tables_that_must_grow(monkeypatch, moving):
    # the start's exactly tested first steps are written before the loop runs, growing
    # the tables they overflow; then the dominance table grows from a single slot pair
    from traj4d.problem import PlanningProblem
    from traj4d.state import State

    obstacles = [{"type": "ellipsoid", "center": ["1500", "-700 + 20 * t", "250"] if moving
                  else [1500, -200, 250], "semi_axes": [250, 250, 200]}]
    s = load_scenario(tiny(obstacles=obstacles))
    problem = PlanningProblem.from_scenario(s).with_start(
        State(x=337.0, y=41.0, h=262.0, v=55.0, heading=85.0, t=2.0))
    normal = Search(s).run(Weighting(weight=1.0), problem=problem)
    monkeypatch.setattr(session, "INITIAL_CAPACITY", 1)
    monkeypatch.setattr(session, "DOM_TABLE_SIZE", 2)
    grows = []
    real_grow = _Tables.grow

    def counted(tables):
        grows.append(int(tables.reg[core.Reg.NREC]))
        real_grow(tables)

    monkeypatch.setattr(_Tables, "grow", counted)
    grown = Search(s).run(Weighting(weight=1.0), problem=problem)
    assert normal.status == grown.status == "ok"
    assert grows and grows[0] <= 1  # the start's first steps grew the tables
    assert normal.stats["expansions"] == grown.stats["expansions"] > 3
    np.testing.assert_array_equal(normal.points, grown.points)
