"""The grader on exercise 09-ccd: the solution gets full marks, the generated
stub 0, and typical wrong versions land in between with feedback that names
the mistake."""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest

from toon3d import book
from toon3d.grade import grade, grade_source

ROOT = Path(__file__).resolve().parents[1]
EXERCISE = "09-ccd"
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
    assert r.max_score == book.load().exercise(EXERCISE).max_score == 5
    failing = [c.feedback() for f in r.functions for c in f.checks if not c.passed]
    assert r.score == 5, failing


def test_stub_gets_zero_and_says_not_implemented():
    r = grade(STUB, EXERCISE)
    assert r.score == 0
    assert r.function("ccd_sweep").status == "not implemented"


FUNCTION = "ccd_sweep"
WRONG = {
    "base first": (("for i in range(len(p) - 2, -1, -1):", "for i in range(0, len(p) - 1):"),
                   "from the base outwards", True),
    "last joint only": (("for i in range(len(p) - 2, -1, -1):", "for i in [len(p) - 2]:"),
                        "only the last joint", True),
    "rotates about the origin": (("        p[i + 1:] = rotated + p[i]\n", "        p[i + 1:] = rotated\n"),
                                 "link lengths", False),
    "stale effector": (("a, b = p[-1] - p[i], g - p[i]", "a, b = np.asarray(positions, dtype=float)[-1] - p[i], g - p[i]"),
                       "off by", False),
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
