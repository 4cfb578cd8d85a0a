"""City scale (issue 12): load, search time and peak memory on large grids and many obstacles.

Run by hand from the repository root, e.g.::

    .venv/bin/python bench/scale.py --cases 30/1000/100 30/1000/1 120/6/1 load/10000 --runs 1
    .venv/bin/python bench/scale.py --base /tmp/base/src          # two trees side by side

The worlds are generated from seeds: the paper's space (10,000 x 2,500 x 2,500 ft)
and fig10's vehicle, cost and time grid (``nt``, ``horizon``, ``depth``), with the
spatial grid ``nx = ny = nh = N`` and random ellipsoids and cuboids turned by
``psi``, their full extents 1-6 % of the space's width, none within
``CLEAR`` of the start or the goal. A case ``N/COUNT/W`` plans that world with
``traj4d.plan(..., refine=False, weight=W)``; ``load/COUNT`` only loads it
(``load_scenario`` and ``scenario.world``), ``loadjson/COUNT`` the same world
written as JSON (PyYAML's parser alone takes most of a second or more for
10,000 obstacles). The 6-obstacle case is fig10's own
obstacles on the larger grid; ``city/W`` plans the built-in city (2,506 buildings).

Every run is a fresh process (the trees alternating when ``--base`` is given),
under an address-space limit (``--max-memory-gb``, RLIMIT_AS) so that a case that
would blow up ends as "over memory" instead of taking the machine down. Each
process reports its load seconds (file read, validated, world built), the
search's own ``search_seconds``, the plan's wall seconds (until it stopped, for a
case over memory), expansions, status and its peak RSS (VmHWM);
the table gives medians over ``--runs`` processes. Prints a Markdown table.

This benchmark keeps its own loop rather than the batch machinery's
(bench/through_batch.py, which paper.py, fly.py and fleet.py use): what it measures
is per process. A batch worker runs one run after another, so its ``peak_memory`` is
a high-water mark over all of them, not a run's own peak RSS, and a run over memory
ends in the nanny's kill rather than under an address-space cap that lets it say so;
the load-only cases plan nothing (no batch task), and the load seconds are not apart
from the plan's in a worker's ``wall_seconds``; and ``--base`` runs two source trees
side by side, where a batch's workers import one.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
FIG10 = ROOT / "src" / "traj4d" / "scenarios" / "paper-fig10.yaml"
CITY = ROOT / "src" / "traj4d" / "scenarios" / "city.yaml"  # scripts/make_city.py
#: the issue's cases: (N, obstacles, W); W None: load only
CASES = ["30/1000/100", "30/1000/1", "60/1000/1", "120/6/1", "120/1000/1", "load/10000",
         "loadjson/10000", "30/10000/100", "60/10000/100", "city/2"]
SPACE = (10_000.0, 2_500.0, 2_500.0)  # L, D, H: the paper's
START, GOAL = (0.0, 0.0, 250.0), (10_000.0, 0.0, 250.0)
SIZE = (0.01, 0.06)  # full extents, as fractions of the space's width
CLEAR = 300.0  # ft: no obstacle's bounding sphere comes this close to the start or goal

_CHILD = r"""
import json, sys, time
def vmhwm():
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) * 1024
out = {"status": "?"}
try:
    import traj4d
    from traj4d.scenario import load_scenario
    path, weight, limit = sys.argv[1], sys.argv[2], float(sys.argv[3])
    t0 = time.perf_counter()
    s = load_scenario(path)
    s.world
    out["load"] = time.perf_counter() - t0
    out["status"] = "loaded"
    if weight != "load":
        t0 = time.perf_counter()
        r = traj4d.plan(s, refine=False, weight=float(weight), time_limit=limit)
        out["plan"] = time.perf_counter() - t0
        m = r.metrics
        out.update(status=str(getattr(r.status, "value", r.status)), message=r.message)
        if "out of memory" in (r.message or ""):
            out["status"] = "over memory"
        else:
            out.update(search=m["search_seconds"], expansions=m["expansions"])
except MemoryError:
    out["status"] = "over memory"
out["rss"] = vmhwm()
print(json.dumps(out))
"""


def parse_case(text: str) -> tuple[int | None, int, float | None]:
    """``N/COUNT/W``, ``load/COUNT``, ``loadjson/COUNT`` or ``city/W`` -> (N or None,
    COUNT, W or None); the built-in city is COUNT 0."""
    parts = text.split("/")
    if parts[0] in ("load", "loadjson") and len(parts) == 2:
        return None, int(parts[1]), None
    if parts[0] == "city" and len(parts) == 2:
        return None, 0, float(parts[1])
    if len(parts) != 3:
        raise SystemExit(f"a case is N/COUNT/W, load/COUNT or city/W (got {text!r})")
    return int(parts[0]), int(parts[1]), float(parts[2])


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def random_obstacles(count: int, seed: int) -> list[str]:
    """``count`` flow-style YAML obstacle lines: ellipsoids and cuboids turned by psi,
    anywhere in the space, none near the start or the goal (redrawn until clear)."""
    rng = np.random.default_rng(seed)
    length, width, height = SPACE
    ends = np.array([START, GOAL])
    lines: list[str] = []
    while len(lines) < count:
        n = 2 * (count - len(lines)) + 16
        centre = np.column_stack([rng.uniform(0, length, n), rng.uniform(-width / 2, width / 2, n),
                                  rng.uniform(0, height, n)])
        ext = rng.uniform(*SIZE, (n, 3)) * width  # full extents
        psi = rng.uniform(0, 180, n)
        is_box = rng.random(n) < 0.5
        reach = 0.5 * np.linalg.norm(ext, axis=1)  # bounding-sphere radius
        gap = np.linalg.norm(centre[:, None, :] - ends[None], axis=2).min(axis=1)
        for i in np.flatnonzero(gap > reach + CLEAR):
            if len(lines) == count:
                break
            c = ", ".join(_fmt(v) for v in centre[i])
            k = len(lines)
            if is_box[i]:
                e = ", ".join(_fmt(v) for v in ext[i])
                lines.append(f"  - {{name: B{k}, type: cuboid, center: [{c}], size: [{e}], "
                             f"psi: {_fmt(psi[i])}}}")
            else:
                e = ", ".join(_fmt(v) for v in ext[i] / 2)
                lines.append(f"  - {{name: E{k}, type: ellipsoid, center: [{c}], semi_axes: "
                             f"[{e}], psi: {_fmt(psi[i])}}}")
    return lines


def world_file(folder: Path, n: int, count: int, seed: int) -> Path:
    """fig10 with grid N^3 and ``count`` random obstacles (6: fig10's own), written once."""
    path = folder / f"scale-{n}-{count}-{seed}.yaml"
    if path.exists():
        return path
    head, _, fig10_obstacles = FIG10.read_text().partition("obstacles:\n")
    head = head.replace("name: paper-fig10", f"name: scale-{n}-{count}")
    head = head.replace("grid: {nx: 30, ny: 30, nh: 30,", f"grid: {{nx: {n}, ny: {n}, nh: {n},")
    assert f"nx: {n}," in head, "paper-fig10.yaml's grid line changed"
    body = fig10_obstacles if count == 6 else "\n".join(random_obstacles(count, seed)) + "\n"
    path.write_text(head + "obstacles:\n" + body)
    return path


def as_json(path: Path) -> Path:
    """The scenario file ``path`` rewritten as JSON beside it (written once)."""
    import yaml

    out = path.with_suffix(".json")
    if not out.exists():
        out.write_text(json.dumps(yaml.safe_load(path.read_text())))
    return out


def _limit(gb: float):
    cap = int(gb * 2**30)

    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
    return apply


def run_child(src: str, path: Path, weight: float | None, gb: float, limit: float) -> dict:
    """One fresh process under the memory cap; its JSON line, or a crash's status."""
    env = dict(os.environ, PYTHONPATH=src, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1",
               MKL_NUM_THREADS="1", NUMBA_NUM_THREADS="1")
    arg = "load" if weight is None else repr(weight)
    proc = subprocess.run([sys.executable, "-c", _CHILD, str(path), arg, repr(limit)], env=env,
                          capture_output=True, text=True, timeout=limit + 900,
                          preexec_fn=_limit(gb))
    lines = proc.stdout.strip().splitlines()
    if proc.returncode == 0 and lines:
        return json.loads(lines[-1])
    err = proc.stderr.strip().splitlines()
    over = any("MemoryError" in e or "bad_alloc" in e or "Cannot allocate" in e for e in err)
    return {"status": "over memory" if over else f"crashed ({proc.returncode})",
            "error": err[-1] if err else ""}


def warm(src: str) -> None:
    """Fill the tree's on-disk cache of compiled search code (a first compile is not
    what is measured): one tiny plan of paper-fig10."""
    env = dict(os.environ, PYTHONPATH=src)
    code = ("import traj4d\nfor w in (1.0, 100.0):\n"
            "    traj4d.plan('paper-fig10', refine=False, weight=w, max_expansions=50)")
    subprocess.run([sys.executable, "-c", code], env=env, check=True, timeout=900)


def _med(runs: list[dict], key: str) -> float | None:
    vals = [r[key] for r in runs if r.get(key) is not None]
    return statistics.median(vals) if vals else None


def _cell(x: float | None, spec: str) -> str:
    return "-" if x is None else format(x, spec)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", nargs="+", default=CASES,
                    help="N/COUNT/W, load/COUNT or city/W (default: the issue's cases, city/2)")
    ap.add_argument("--runs", type=int, default=3, help="fresh processes per case and tree")
    ap.add_argument("--max-memory-gb", type=float, default=6.0,
                    help="address-space limit of each process (RLIMIT_AS)")
    ap.add_argument("--time-limit", type=float, default=300.0, help="the plan's time limit, s")
    ap.add_argument("--seed", type=int, default=1, help="seed of the random worlds")
    ap.add_argument("--base", help="a second tree's src/ folder, run side by side")
    ap.add_argument("--new", default=str(ROOT / "src"), help="this tree's src/ folder")
    ap.add_argument("--worlds", help="keep the generated scenario files in this folder")
    args = ap.parse_args()
    cases = [(c, parse_case(c)) for c in args.cases]
    trees = {"new": args.new} if args.base is None else {"base": args.base, "new": args.new}
    for src in trees.values():
        warm(src)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(args.worlds or tmp)
        folder.mkdir(parents=True, exist_ok=True)
        seen: dict[tuple[str, str], list[dict]] = {}
        for name, (n, count, w) in cases:
            path = CITY if count == 0 else world_file(folder, n or 30, count, args.seed)
            if name.startswith("loadjson/"):  # the same world as a JSON file
                path = as_json(path)
            for _ in range(args.runs):
                for label, src in trees.items():
                    out = run_child(src, path, w, args.max_memory_gb, args.time_limit)
                    seen.setdefault((name, label), []).append(out)
                    print(f"  {name} {label}: {json.dumps(out)}", file=sys.stderr, flush=True)
    print(f"\nmemory cap {args.max_memory_gb:g} GB (RLIMIT_AS), time limit "
          f"{args.time_limit:g} s, {args.runs} run(s), seed {args.seed}; medians\n")
    print("| case (N/obstacles/W) | tree | load s | search s | plan s (wall) | expansions | status "
          "| peak RSS GB |")
    print("|---|---|---|---|---|---|---|---|")
    for name, _ in cases:
        for label in trees:
            runs = seen[(name, label)]
            status = ", ".join(sorted({r["status"] for r in runs}))
            exp = sorted({r["expansions"] for r in runs if "expansions" in r})
            rss = _med(runs, "rss")
            print(f"| {name} | {label} | {_cell(_med(runs, 'load'), '.3g')} | "
                  f"{_cell(_med(runs, 'search'), '.3g')} | {_cell(_med(runs, 'plan'), '.3g')} | "
                  f"{'/'.join(f'{e:,}' for e in exp) or '-'} | {status} | "
                  f"{_cell(None if rss is None else rss / 2**30, '.2f')} |", flush=True)


if __name__ == "__main__":
    main()
