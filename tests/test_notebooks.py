"""Every ready notebook runs top to bottom in a real Jupyter kernel, with 3D
views rendered headless as PNGs; committed notebooks carry no outputs."""

import subprocess
from pathlib import Path

import pytest

from toon3d import book, notebooks

ROOT = Path(__file__).resolve().parents[1]
BOOK = book.load()


def ready_notebooks():
    paths = []
    for c in BOOK.ready:
        paths.append(c.notebook)
        for e in c.exercises:
            paths += [e.solution, e.notebook]
    return paths


def committed_notebooks():
    out = subprocess.run(["git", "ls-files", "*.ipynb"], cwd=ROOT, capture_output=True, text=True)
    files = out.stdout.split() if out.returncode == 0 else []
    # Also the ones not yet committed, so a forgotten strip fails before the commit.
    files += [str(p.relative_to(ROOT)) for d in ("chapters", "solutions", "exercises")
              for p in (ROOT / d).glob("*.ipynb")]
    return sorted(set(files))


@pytest.mark.notebook
@pytest.mark.parametrize("path", ready_notebooks())
def test_notebook_executes(path):
    nb = notebooks.execute(ROOT / path)
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs
              if o.output_type == "error"]
    assert not errors
    if path.startswith("chapters/"):
        assert notebooks.images(nb), f"{path} shows no figures"


@pytest.mark.parametrize("path", committed_notebooks())
def test_committed_notebooks_have_no_outputs(path):
    nb = notebooks.read(ROOT / path)
    assert not notebooks.has_outputs(nb), f"{path}: strip outputs before committing"
