"""The grader on exercise 08-slerp: the solution gets full marks, the generated
stub 0, and typical wrong versions land in between with feedback that names
the mistake."""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest

from toon3d import book
from toon3d.grade import grade, grade_source

ROOT = Path(__file__).resolve().parents[1]
EXERCISE = "08-slerp"
SOLUTION = ROOT / "solutions" / f"{EXERCISE}.ipynb"
STUB = ROOT / "exercises" / f"{EXERCISE}.ipynb"


def solution_code() -> str:
    """The solution notebook's code cells (imports and functions), without
    the in-notebook check calls, as one Python source."""
    nb = nbformat.read(SOLUTION, as_version=4)
    cells = [c.source for c in nb.cells if c.cell_type == "code" and "check(" not in c.source]
    return "\n\n".join(cells).replace("    ### BEGIN SOLUTION\n", "").replace("    ### END SOLUTION\n", "")


CORRECT = solution_code()


def test_solution_gets_full_marks():
    r = grade(SOLUTION, EXERCISE)
    assert r.max_score == book.load().exercise(EXERCISE).max_score == 4
    failing = [c.feedback() for f in r.functions for c in f.checks if not c.passed]
    assert r.score == 4, failing


def test_stub_gets_zero_and_says_not_implemented():
    r = grade(STUB, EXERCISE)
    assert r.score == 0
    assert r.function("slerp").status == "not implemented"


FUNCTION = "slerp"
WRONG = {
    "the long way round": (("if d < 0.0:", "if False:"), "long way round", True),
    "divides by sin(0)": (("if d > 0.9995:", "if False:"), "NaN", True),
    "nlerp": (("theta = np.arccos(min(d, 1.0))", "theta = 1e-9"), "nlerp", True),
    "inputs not normalised": (("q0 = np.asarray(q0, dtype=float) / np.linalg.norm(q0)",
                               "q0 = np.asarray(q0, dtype=float)"), "normalise q0 and q1", True),
}


@pytest.mark.parametrize("mistake", sorted(WRONG))
def test_wrong_versions_land_in_between_with_a_reason(mistake):
    (old, new), words, partial = WRONG[mistake]
    assert old in CORRECT, f"the solution changed: {old!r} is not in it"
    r = grade_source(CORRECT.replace(old, new, 1), EXERCISE)
    # A partly right function keeps the points of the checks it passes; a
    # wrong formula gets none, but the feedback must still name the mistake.
    assert (0 < r.score if partial else 0 <= r.score) and r.score < r.max_score, r.table()
    f = r.function(FUNCTION)
    assert words in f.feedback(), f.feedback()
    failed = [c for c in f.checks if not c.passed]
    assert any(c.inputs for c in failed), "the smallest failing input is reported"
