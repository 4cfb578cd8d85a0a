"""A fuzz run: generate, check, shrink the failures, write them as fixtures, tabulate.

Used by the short run in the test suite (tests/fuzz/test_fuzz.py) and the long
one (``make fuzz``, bench/fuzz.py). A failure is written once per signature
(its kind and its message without numbers), shrunk first, as a YAML scenario
whose first line says what goes wrong and whose second line holds the run
options (``# fuzz: {...}``), ready to become a fixture in tests/data/fuzz-found/.
"""

from __future__ import annotations

import json
import re
import shutil
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from .check import (
    DEFAULT_BUDGET,
    FAILURE_KINDS,
    KNOWN_STATUSES,
    Budget,
    Outcome,
    dump_yaml,
    run_example,
)
from .generate import MESH_DIR, Example, RunOptions, cli_args, generate
from .shrink import shrink

FIXTURE_HEADER = "# fuzz: "
XFAIL_HEADER = "# xfail: "
XFAIL_LOAD_HEADER = "# xfail-load: "  # fails on main only when the machine is loaded


@dataclass
class Report:
    """Counts of one run, and the distinct failures found (with their fixture files)."""

    seed: int
    examples: int = 0
    invalid: int = 0
    statuses: Counter = field(default_factory=Counter)
    failures: Counter = field(default_factory=Counter)  # by kind, every example counted
    failing_examples: int = 0
    no_path_confirmed: int = 0
    reference_skipped: int = 0
    cli_runs: int = 0
    refined_runs: int = 0
    seconds: float = 0.0
    found: list[dict[str, Any]] = field(default_factory=list)  # distinct: signature, file, ...
    invalid_messages: Counter = field(default_factory=Counter)

    def add(self, ex: Example, out: Outcome) -> None:
        self.examples += 1
        if out.invalid is not None:
            self.invalid += 1
            self.invalid_messages[_signature("invalid", out.invalid)] += 1
            return
        self.statuses[out.status or "(none)"] += 1
        self.refined_runs += int(ex.options.refine)
        self.cli_runs += int(ex.options.cli)
        for kind in out.kinds:
            self.failures[kind] += 1
        self.failing_examples += int(bool(out.failures))
        if out.status == "no_path" and out.reference == "agrees":
            self.no_path_confirmed += 1
        if out.reference in ("too large", "too slow"):
            self.reference_skipped += 1

    def table(self) -> str:
        """The outcome table of issue 10, as aligned text."""
        rows: list[tuple[str, str]] = [
            ("seed", str(self.seed)),
            ("examples run", str(self.examples)),
            ("  refused as bad input (generator)", str(self.invalid)),
            ("  planned with refinement", str(self.refined_runs)),
            ("  also run through the CLI", str(self.cli_runs)),
        ]
        for status in (*KNOWN_STATUSES, *sorted(set(self.statuses) - set(KNOWN_STATUSES))):
            rows.append((f"status {status}", str(self.statuses.get(status, 0))))
        rows += [
            ("no_path confirmed by the reference", str(self.no_path_confirmed)),
            ("reference search skipped (too large or slow)", str(self.reference_skipped)),
            ("examples with a failure", str(self.failing_examples)),
        ]
        labels = {
            "verify_coarse": "verification failures (coarse)",
            "verify_refined": "verification failures (refined)",
            "sampled": "sampled points inside an obstacle",
            "seam": "sampled points on a seam (between touching obstacles)",
            "internal": "internal errors (path failed verification)",
            "no_path": "no_path disagreements",
            "cost": "cost outside [optimum, W x optimum]",
            "exception": "exceptions",
            "overrun": "time-limit overruns",
            "hang": "hangs (killed)",
            "crash": "crashes",
            "status": "unknown or error statuses",
            "cli": "CLI failures",
            "refine": "refinements infeasible from the start",
        }
        for kind in FAILURE_KINDS:
            rows.append((f"  {labels[kind]}", str(self.failures.get(kind, 0))))
        rows += [
            ("distinct failures written", str(len(self.found))),
            ("seconds", f"{self.seconds:.0f}"),
        ]
        width = max(len(a) for a, _ in rows)
        lines = [f"{a:<{width}}  {b:>6}" for a, b in rows]
        for f in self.found:
            lines.append(f"- {f['kind']}: {f['message'][:150]}  -> {f['file']}")
        return "\n".join(lines)


def _signature(kind: str, message: str) -> str:
    """The kind and the message with its numbers, quotes and names blurred."""
    text = re.sub(r"'[^']*'", "'*'", message)
    text = re.sub(r"[-+]?\d[\d.eE+-]*", "#", text)
    return f"{kind}: {text[:120]}"


def write_fixture(ex: Example, out: Outcome, kind: str, path: Path) -> Path:
    """``ex`` as a YAML scenario at ``path``: line 1 says what goes wrong, line 2 the run."""
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = json.loads(json.dumps(ex.doc))
    for ob in doc.get("obstacles") or []:
        if ob.get("type") != "mesh":
            continue
        src = Path(ex.base_dir or ".", ob["file"]).resolve()
        if src.parent == MESH_DIR.resolve():
            rel = Path("../../../src/traj4d/scenarios/meshes") / src.name
            ob["file"] = rel.as_posix()
        else:  # a generated mesh travels with its fixture
            target = path.with_name(f"{path.stem}-{src.name}")
            shutil.copyfile(src, target)
            ob["file"] = target.name
    message = next(m for k, m in out.failures if k == kind)
    meta = {"kind": kind, "seed": ex.seed, "index": ex.index, "options": ex.options.to_dict()}
    header = f"# {kind}: {' '.join(message.split())}\n{FIXTURE_HEADER}{json.dumps(meta)}\n"
    path.write_text(header + dump_yaml(doc))
    return path


def read_fixture(path: Path) -> tuple[Example, str, str | None]:
    """(example, the kind it failed with, the xfail reason if the file carries one).

    A reason from an ``# xfail-load:`` line starts with ``load: `` (a failure that
    shows only on a loaded machine: not strict).
    """
    text = Path(path).read_text()
    meta: dict[str, Any] = {}
    reason = None
    for line in text.splitlines():
        if line.startswith(FIXTURE_HEADER):
            meta = json.loads(line[len(FIXTURE_HEADER):])
        elif line.startswith(XFAIL_HEADER):
            reason = line[len(XFAIL_HEADER):].strip()
        elif line.startswith(XFAIL_LOAD_HEADER):
            reason = "load: " + line[len(XFAIL_LOAD_HEADER):].strip()
    doc = yaml.safe_load(text)
    ex = Example(doc, RunOptions.from_dict(meta.get("options", {})), int(meta.get("seed", 0)),
                 int(meta.get("index", 0)), base_dir=str(Path(path).parent.resolve()))
    return ex, str(meta.get("kind", "")), reason


def fuzz(
    seed: int,
    examples: int,
    workdir: Path,
    *,
    found_dir: Path | None = None,
    shrink_failures: bool = True,
    shrink_runs: int = 60,
    budget: Budget = DEFAULT_BUDGET,
    time_limit: float | None = None,
    log: Callable[[str], None] | None = None,
) -> Report:
    """Run ``examples`` examples of ``seed``; shrink and write each distinct failure.

    ``time_limit`` replaces every example's own (2-10 s) limit when given.
    """
    t0 = time.monotonic()
    report = Report(seed=seed)
    workdir = Path(workdir)
    try:
        _loop(seed, examples, workdir, found_dir, shrink_failures, shrink_runs, budget,
              time_limit, log, report)
    except KeyboardInterrupt:  # a long run stopped by hand still prints its table
        if log:
            log("interrupted")
    report.seconds = time.monotonic() - t0
    return report


def _loop(seed, examples, workdir, found_dir, shrink_failures, shrink_runs, budget,
          time_limit, log, report) -> None:
    seen: set[str] = set()
    for index in range(examples):
        ex = generate(seed, index, workdir)
        if time_limit is not None:
            o = replace(ex.options, time_limit=float(time_limit))
            ex = replace(ex, options=replace(o, cli_args=cli_args(o)) if o.cli else o)
        out = run_example(ex, workdir / f"run-{index}", budget)
        report.add(ex, out)
        if log:
            what = out.invalid and f"invalid: {out.invalid[:100]}" or out.status
            bad = "; ".join(f"{k}: {m[:120]}" for k, m in out.failures)
            log(f"[{index}] {what} {out.seconds:.2f}s {out.reference}" + (f"  FAIL {bad}"
                                                                         if bad else ""))
        for kind, message in out.failures:
            sig = _signature(kind, message)
            if sig in seen:
                continue
            seen.add(sig)
            small, small_out = ex, out
            if shrink_failures:
                small, shrunk_out, steps = shrink(ex, kind, workdir / f"shrink-{index}",
                                                  max_runs=shrink_runs, budget=budget, log=log)
                small_out = shrunk_out or out
            entry = {"kind": kind, "message": message, "index": index, "signature": sig}
            if found_dir is not None:
                name = f"seed{seed}-{index}-{kind}.yaml"
                entry["file"] = str(write_fixture(small, small_out, kind, Path(found_dir) / name))
            else:
                entry["file"] = "(not written)"
            report.found.append(entry)
