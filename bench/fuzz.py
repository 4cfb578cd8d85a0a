"""The fuzzer's long run (issue 10): ``make fuzz`` or ``bench/fuzz.py --examples N --seed S``.

Generates N random small scenarios from seed S (tests/fuzz/generate.py), plans
and checks each one (tests/fuzz/check.py: verifier, exhaustive reference for
no_path, time limit, CLI on a fraction), shrinks every distinct failure and
writes it as a YAML scenario to ``--found`` (default out/fuzz-found/), then
prints the table of outcomes. One process, one example at a time (plus one
forked child per example). Exit code 1 when a failure was found.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.fuzz.check import Budget  # noqa: E402
from tests.fuzz.runner import fuzz  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--examples", type=int, default=200, help="number of examples (default 200)")
    p.add_argument("--seed", type=int, default=0, help="the run's seed (default 0)")
    p.add_argument("--found", default=str(ROOT / "out" / "fuzz-found"),
                   help="where shrunk failures are written as YAML")
    p.add_argument("--no-shrink", action="store_true", help="write failures as generated")
    p.add_argument("--shrink-runs", type=int, default=40, help="runs per shrink (default 40)")
    p.add_argument("--reference-seconds", type=float, default=60.0,
                   help="longest reference search per example (default 60)")
    p.add_argument("--no-cost-check", action="store_true",
                   help="do not check ok costs against the reference (faster)")
    p.add_argument("--verbose", action="store_true", help="one line per example")
    args = p.parse_args(argv)

    def stop(signum, frame):  # SIGTERM too ends the run with its table (nohup ignores SIGINT)
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, stop)

    import traj4d

    traj4d.plan("paper-fig10", refine=False, time_limit=60)  # load the compiled search once
    budget = Budget(reference_seconds=args.reference_seconds, cost_check=not args.no_cost_check)
    with tempfile.TemporaryDirectory(prefix="traj4d-fuzz-") as work:
        report = fuzz(
            args.seed,
            args.examples,
            Path(work),
            found_dir=Path(args.found),
            shrink_failures=not args.no_shrink,
            shrink_runs=args.shrink_runs,
            budget=budget,
            log=(lambda line: print(line, flush=True)) if args.verbose else None,
        )
    print(report.table())
    return 1 if report.found else 0


if __name__ == "__main__":
    sys.exit(main())
