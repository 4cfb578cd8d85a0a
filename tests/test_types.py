"""Types: mypy is clean on geometry/, search/ and the public API ([tool.mypy] in
pyproject.toml), and the package says it is typed (PEP 561)."""

from __future__ import annotations

import subprocess
import sys
from importlib import resources
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_mypy_is_clean_on_the_typed_modules() -> None:
    proc = subprocess.run([sys.executable, "-m", "mypy", "--no-error-summary"], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_the_package_ships_py_typed() -> None:
    assert (resources.files("traj4d") / "py.typed").is_file()
