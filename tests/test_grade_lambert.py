"""The grader on exercise 04-lambert: the solution gets full marks, the
generated stub 0, and typical wrong versions land in between with feedback
that names the mistake."""

from __future__ import annotations

import base64
from pathlib import Path

import nbformat
import numpy as np
import pytest

from toon3d import book, shade
from toon3d.grade import grade, grade_source
from toon3d.grade.exercises import e04_lambert

ROOT = Path(__file__).resolve().parents[1]
EXERCISE = "04-lambert"
SOLUTION = ROOT / "solutions" / f"{EXERCISE}.ipynb"
STUB = ROOT / "exercises" / f"{EXERCISE}.ipynb"

pytestmark = pytest.mark.xdist_group("grade")


def solution_code() -> str:
    """The solution notebook's code cells without the check calls, as one source."""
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
    assert r.function("lambert").status == "not implemented"


LOOP_LINE = "        total += colour * max(0.0, float(np.dot(n, l)))   # a light behind adds nothing\n"
DIRECTION = "        to_light = xyz - np.asarray(point, dtype=float) if w != 0 else xyz\n"

# (what to replace in the solution, by what) pairs, and words the feedback must contain.
WRONG = {
    "no clamp": ([("max(0.0, float(np.dot(n, l)))", "float(np.dot(n, l))")],
                 "clamp each light's n . l at zero"),
    "clamps the sum": ([(LOOP_LINE, "        total += colour * float(np.dot(n, l))\n"),
                        ("    return total\n", "    return np.maximum(total, 0.0)\n")],
                       "not the sum"),
    "normal not normalised": ([("    n = n / np.linalg.norm(n)\n", "")], "normalise the normal"),
    "light vector not normalised": ([("l = to_light / np.linalg.norm(to_light)", "l = to_light")],
                                    "normalise the vector towards the light"),
    "light vector reversed": ([(DIRECTION, DIRECTION.replace("to_light = ", "to_light = -(")
                                .replace(" else xyz\n", " else xyz)\n"))],
                              "points the wrong way"),
    "point light used as a direction": ([(DIRECTION, "        to_light = xyz\n")],
                                        "xyz - point, not xyz"),
    "directional light used as a point": (
        [(DIRECTION, "        to_light = xyz - np.asarray(point, dtype=float)\n")],
        "do not subtract the point"),
    "colours ignored": ([("total += colour *", "total += np.ones(3) *")], "RGB colour"),
    "first light only": ([(LOOP_LINE, LOOP_LINE + "        break\n")], "all the lights"),
    "normalises its argument in place": (
        [("    n = np.asarray(normal, dtype=float)\n    n = n / np.linalg.norm(n)\n",
          "    n = normal\n    n /= np.linalg.norm(n)\n")],
        "changed its argument normal in place"),
}


@pytest.mark.parametrize("mistake", WRONG)
def test_wrong_versions_land_in_between_with_a_reason(mistake):
    edits, words = WRONG[mistake]
    code = CORRECT
    for old, new in edits:
        assert old in code, f"the solution changed: {old!r} is not in it"
        code = code.replace(old, new, 1)
    r = grade_source(code, EXERCISE)
    assert 0 < r.score < r.max_score, r.table()
    f = r.function("lambert")
    assert words in f.feedback(), f.feedback()
    failed = [c for c in f.checks if not c.passed]
    assert any(c.inputs for c in failed), "the failing input is reported"


def test_a_grey_level_instead_of_rgb_scores_zero_and_says_so():
    """Every check needs an RGB answer: a single number fails all of them, and
    the feedback says what shape was expected."""
    r = grade_source(CORRECT.replace("    return total\n", "    return float(total.mean())\n"),
                     EXERCISE)
    assert r.score == 0
    assert "should have shape (3,)" in r.function("lambert").feedback()


def test_a_failure_shows_expected_got_and_a_picture():
    code = CORRECT.replace("max(0.0, float(np.dot(n, l)))", "float(np.dot(n, l))")
    r = grade_source(code, EXERCISE)
    c = next(c for c in r.function("lambert").checks if c.status == "failed" and c.picture)
    text = c.feedback()
    assert "expected:" in text and "got:" in text
    assert base64.b64decode(c.picture).startswith(b"\x89PNG")


def test_the_checks_oracle_is_the_library():
    """The loop the hints are built from (no mistakes switched on) equals
    toon3d.shade.lambert on random inputs, point and directional lights mixed."""
    rng = np.random.default_rng(0)
    for _ in range(50):
        k = rng.integers(1, 5)
        pos = np.concatenate([rng.normal(size=(k, 3)) * 3, rng.integers(0, 2, (k, 1))], axis=1)
        col = rng.uniform(0, 1, (k, 3))
        p, n = rng.normal(size=3), rng.normal(size=3)
        want = np.asarray(shade.lambert(n, p, shade.from_positions(pos, col)))
        np.testing.assert_allclose(e04_lambert.variant(p, n, pos, col), want, atol=1e-12)
        np.testing.assert_allclose(e04_lambert.expected(p, n, pos, col), want, atol=1e-12)
