"""The grader on exercise 09-ccd: the solution gets full marks, the generated
stub 0, and typical wrong versions land in between with feedback that names
the mistake."""

from __future__ import annotations

import pytest

from exercise_grading import (apply_edits, assert_mistake_reported, assert_solution_gets_full_marks,
                              assert_stub_gets_zero, solution_code)

EXERCISE = "09-ccd"
CORRECT = solution_code(EXERCISE)


def test_solution_gets_full_marks():
    assert_solution_gets_full_marks(EXERCISE, 5)


def test_stub_gets_zero_and_says_not_implemented():
    assert_stub_gets_zero(EXERCISE)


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
    edit, words, partial = WRONG[mistake]
    assert_mistake_reported(EXERCISE, apply_edits(CORRECT, [edit]), FUNCTION, words, partial=partial)
