"""docs/figures are not stale: what determines each paper figure is what its manifest says.

scripts/make_figures.py writes docs/figures/figures.json: per figure, the SHA-256 of
the scenario document, of the planned result's samples (rounded) and of the drawing
code, and of the PNG it wrote. Here the inputs are recomputed from the current code
(planning the five examples takes seconds) and compared; rendering again and comparing
pixels would be slower and break on every matplotlib or FreeType update.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ROOT / "docs" / "figures"
STALE = "docs/figures are stale: run scripts/make_figures.py"


@pytest.fixture(scope="module")
def make_figures():
    spec = importlib.util.spec_from_file_location("make_figures", ROOT / "scripts" /
                                                  "make_figures.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def manifest(make_figures) -> dict:
    found = make_figures.read_manifest(FIGURES)
    assert found, f"no {make_figures.MANIFEST}: {STALE}"
    return found


def test_the_manifest_covers_the_paper_figures(make_figures, manifest) -> None:
    assert set(make_figures.PAPER) <= set(manifest)


@pytest.mark.parametrize("name", ["paper-fig10", "paper-fig11", "paper-fig12", "paper-fig13",
                                  "paper-fig14"])
def test_a_figure_is_drawn_from_the_current_inputs(make_figures, manifest, name: str) -> None:
    entry = manifest[name]
    png = FIGURES / f"{name}.png"
    assert make_figures._digest(png.read_bytes()) == entry["png"], \
        f"{png.name} is not the file the script wrote: {STALE}"
    assert entry["dpi"] == f"{make_figures.DPI:g}", f"drawn at another --dpi: {STALE}"
    _, result = make_figures.plan(name)
    now = make_figures.inputs(name, result)
    changed = [key for key, digest in now.items() if entry.get(key) != digest]
    assert not changed, f"{name}: the {' and the '.join(changed)} changed: {STALE}"


def test_the_drawing_digest_follows_code_not_docstrings(make_figures, tmp_path) -> None:
    base = 'def f(x):\n    """What f does."""\n    return x + 1  # one more\n'
    path = tmp_path / "m.py"
    path.write_text(base)
    before = make_figures.code_digest(path)
    path.write_text(base.replace("What f does.", "f, explained anew.").replace("one more",
                                                                             "the next"))
    assert make_figures.code_digest(path) == before
    path.write_text(base.replace("x + 1", "x + 2"))
    assert make_figures.code_digest(path) != before


def test_the_drawing_digest_is_the_same_on_every_python(make_figures) -> None:
    import ast

    tree = ast.parse("def f(x):\n    return x\n")
    plain = make_figures._tree(tree)
    tree.body[0].type_params = []  # what Python 3.12 adds, empty, to every def
    assert make_figures._tree(tree) == plain
    tree.body[0].returns = ast.Name("int")
    assert make_figures._tree(tree) != plain
