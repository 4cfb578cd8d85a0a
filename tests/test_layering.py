"""The import layering of docs/architecture.md, checked mechanically.

``lint-imports`` checks the contracts in pyproject.toml's ``[tool.importlinter]``:
the one-way layer order, and which modules may import casadi, fcl, trimesh,
matplotlib and numba. The other tests hold the contracts themselves to
docs/architecture.md (so that they are not weakened silently) and check that the
light entry points stay light.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# docs/architecture.md: `errors, expressions` <- `geometry, vehicle, trajectory` <- `scenario` <-
# `search`, `verify` <- `refine` <- `api`, `io`, `plotting` <- `cli`; top to bottom here.
# result.py sits with trajectory (it may import trajectory only); expressions imports errors.
# grid.py (the search grid, issue 9) sits below geometry: scenario, search, verification,
# refine, plotting and geometry/frames.py may all read it; it imports only numpy (and errors).
# kinematics.py (the constant-acceleration flight law, issue 9) sits beside it, below
# trajectory, geometry and refine, which all fly by it; it imports only numpy.
# Issue 13: geography.py (the ENU frame at an origin, the RFC 3339 clock) sits beside
# geometry, below scenario, which holds an Origin; units.py (ft <-> m) at the bottom;
# export/ (traj4d export) beside api and io: it reads results, scenarios and verifies.
# validity.py (the MotionValidator interface, Combined) beside result, above geometry.
# progress.py (the reporters of a long plan's progress) beside units: it imports no traj4d.
# provenance.py (where a result came from) beside problem: it reads a scenario and options.
# viewer/ (the interactive view, plotly) just above plotting: it draws the plots' own surfaces.
DESIGN_LAYERS = [
    "__main__",
    "cli",
    "batch",
    "fleet | flight | simulate",
    "viewer",
    "api | io | plotting | schema | export | tracks",
    "refine",
    "search | verification",
    "problem | provenance",
    "scenario",
    "result | validity",
    "geometry | vehicle | trajectory | geography",
    "grid | kinematics | state",
    "expressions | options | units | progress | writing | version",
    "errors",
]

# external package -> the only modules allowed to import it directly
DESIGN_EXTERNAL = {
    "casadi": {"traj4d.refine.**", "traj4d.expressions"},
    "fcl": {"traj4d.geometry.**"},
    "trimesh": {"traj4d.geometry.**"},
    "matplotlib": {"traj4d.plotting.**"},
    # the interactive view: one page of plotly's JavaScript, built in one package
    "plotly": {"traj4d.viewer.**"},
    # the compiled search, and the compiled exact distances of the safety margins
    "numba": {"traj4d.search.**", "traj4d.geometry.distance_kernels",
              "traj4d.geometry.group_kernels", "traj4d.geometry.translation_kernels"},
    # geodesy in one module; the export formats' own libraries in the export package
    "pymap3d": {"traj4d.geography"},
    "fastkml": {"traj4d.export.**"},
    "uas_standards": {"traj4d.export.**", "traj4d.scenario.intents"},
    # planar geometry: the prism's footprint, the F3548 outlines, reading GeoJSON zones,
    # joining the parts of a zone or an intent into whole areas
    "shapely": {"traj4d.geometry.**", "traj4d.export.**", "traj4d.scenario.zones",
                "traj4d.scenario.areas"},
}

HEAVY = ("numpy", "casadi", "matplotlib", "plotly", "fcl", "trimesh", "pydantic", "yaml",
         "pymap3d", "shapely", "fastkml", "uas_standards")


def _config() -> dict:
    with open(ROOT / "pyproject.toml", "rb") as f:
        return tomllib.load(f)["tool"]["importlinter"]


def test_lint_imports_keeps_every_contract() -> None:
    pytest.importorskip(
        "importlinter", reason="import-linter is not installed (pip install .[test])"
    )
    exe = Path(sys.executable).with_name("lint-imports")
    if not exe.exists():
        pytest.skip(f"import-linter is installed but {exe} is missing")
    proc = subprocess.run(
        [str(exe), "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    output = proc.stdout + proc.stderr
    assert proc.returncode == 0, f"lint-imports exited {proc.returncode}:\n{output}"
    assert "0 broken" in output, output


def test_contracts_state_design_md() -> None:
    config = _config()
    assert config["root_package"] == "traj4d"
    assert config.get("include_external_packages") is True
    contracts = config["contracts"]

    layers = [c for c in contracts if c["type"] == "layers"]
    assert len(layers) == 1
    assert layers[0]["containers"] == ["traj4d"]
    assert layers[0].get("exhaustive") is True, "every new module must be given a layer"
    assert not layers[0].get("ignore_imports"), "no exceptions to the layer order"
    assert layers[0]["layers"] == DESIGN_LAYERS

    for package, allowed in DESIGN_EXTERNAL.items():
        found = [
            c for c in contracts if c["type"] == "forbidden" and package in c["forbidden_modules"]
        ]
        assert len(found) == 1, package
        (c,) = found
        assert c["source_modules"] == ["traj4d"], package
        importers = {
            rule.split("->")[0].strip()
            for rule in c.get("ignore_imports", [])
            if rule.split("->")[1].strip() == package
        }
        assert importers == allowed, package


def _modules_after(code: str) -> set[str]:
    """The heavy top-level packages loaded after running ``code`` in a fresh interpreter."""
    probe = (
        "import sys\n"
        + textwrap.dedent(code)
        + f"\nprint('HEAVY:', *sorted(m for m in {HEAVY!r} if m in sys.modules))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    (line,) = [x for x in proc.stdout.splitlines() if x.startswith("HEAVY:")]
    return set(line.split()[1:])


def test_import_traj4d_is_light() -> None:
    assert _modules_after("import traj4d") == set()


def test_help_is_light() -> None:
    loaded = _modules_after(
        """
        import runpy
        sys.argv = ["traj4d", "--help"]
        try:
            runpy.run_module("traj4d", run_name="__main__", alter_sys=True)
        except SystemExit as exc:
            assert exc.code == 0, exc.code
        """
    )
    assert loaded == set()


@pytest.mark.parametrize(
    "module",
    [
        "traj4d.scenario",
        "traj4d.api",
        "traj4d.io",
        "traj4d.verification",
        "traj4d.plotting",
        "traj4d.schema",
        "traj4d.viewer",
    ],
)
def test_modules_defer_casadi_and_matplotlib(module: str) -> None:
    loaded = _modules_after(f"import {module}")
    assert not loaded & {"casadi", "matplotlib", "plotly"}, loaded


def test_plan_without_refinement_never_loads_casadi_or_matplotlib(tmp_path: Path) -> None:
    loaded = _modules_after(
        f"""
        from traj4d.cli import main
        assert main(["plan", "paper-fig10", "--no-refine", "--quiet",
                     "--out", {str(tmp_path / "r.json")!r}]) == 0
        assert main(["verify", "paper-fig10", {str(tmp_path / "r.json")!r}]) == 0
        """
    )
    assert not loaded & {"casadi", "matplotlib"}, loaded


def test_a_scenario_without_origin_never_loads_the_geography_libraries() -> None:
    loaded = _modules_after(
        """
        from traj4d.scenario import load_scenario
        load_scenario("paper-fig10")
        """
    )
    assert not loaded & {"pymap3d", "shapely", "fastkml", "uas_standards"}, loaded
