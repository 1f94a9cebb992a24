"""Every exercise's check passes with its key and fails with a plausible wrong answer, and the
notebooks and the registry name the same exercises."""

import re
from pathlib import Path

import numpy as np
import pytest

from stlreach_lite import exercises

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
ALL = exercises.all_exercises()


def test_every_checked_exercise_is_registered_and_every_registered_one_is_in_its_notebook():
    in_notebooks = set()
    for path in NOTEBOOKS.glob("[0-9][0-9]_*.py"):
        ids = set(re.findall(r"exercises\.check\(\s*\"(\d\d\.\d+)\"", path.read_text()))
        assert all(i.startswith(path.name[:2] + ".") for i in ids), (path.name, ids)
        in_notebooks |= ids
    assert in_notebooks == set(ALL)


@pytest.mark.parametrize("exercise_id", sorted(ALL))
def test_the_key_passes_and_each_wrong_answer_fails(exercise_id):
    exercise = ALL[exercise_id]
    right = exercises.check(exercise_id, exercises.solution(exercise_id))
    assert right.correct is True, right
    for answer in exercise.wrong:
        verdict = exercises.check(exercise_id, answer)
        assert verdict.correct is False, (answer, verdict)
        assert exercise.hint in verdict.message


def test_an_unanswered_exercise_says_so_and_a_malformed_answer_is_wrong_with_a_reason():
    verdict = exercises.check("01.3", ...)
    assert verdict.correct is None and "replace `...`" in str(verdict)
    malformed = exercises.check("01.3", "the obstacle")  # a number is asked for
    assert malformed.correct is False and "could not compare your answer" in malformed.message
    with pytest.raises(ValueError, match="answer one of 'yes', 'no'"):
        exercises.one_of("yes", "no")("maybe", "yes")
    with pytest.raises(KeyError, match="no exercise '99.9'"):
        exercises.check("99.9", 1)


def test_a_function_answer_is_judged_on_every_case_and_a_mismatch_names_the_case_and_both_values():
    compare = exercises.same_function(lambda x: 2.0 * x, lambda: [(1.0,), (np.arange(3.0),)])
    assert compare(lambda x: x + x, None) is True
    with pytest.raises(exercises.Mismatch, match=r"case 2 .*expected \[0\. 2\. 4\.\], got \[0\. 1\. 4\.\]"):
        compare(lambda x: x ** 2 if np.ndim(x) else 2.0, None)
    with pytest.raises(exercises.Mismatch, match="case 1 .*raised ZeroDivisionError"):
        compare(lambda x: 1 / 0, None)
    with pytest.raises(exercises.Mismatch, match="returned None"):
        compare(lambda x: None, None)
    with pytest.raises(exercises.Mismatch, match=r"expected shape \(\)"):
        compare(lambda x: [x, x], None)
    with pytest.raises(exercises.NotAnswered):
        compare(lambda x: ..., None)

    def unwritten(x):
        raise NotImplementedError
    with pytest.raises(exercises.NotAnswered):
        compare(unwritten, None)
    with pytest.raises(ValueError, match="pass the function itself"):
        compare(3.0, None)


@pytest.mark.parametrize("exercise_id", sorted(i for i, e in ALL.items() if e.takes_function))
def test_a_build_it_key_is_a_function_written_from_scratch_not_the_library_reference(exercise_id):
    """A Build it exercise's key is the teacher's few lines; judging it against the library is the test
    above, so the key must not simply be the reference it is compared with."""
    solution = exercises.solution(exercise_id)
    assert ALL[exercise_id].wrong and callable(solution), solution
    assert solution.__module__.startswith("stlreach_lite.exercises"), solution


def test_a_function_that_returns_several_values_is_judged_on_each_and_a_mismatch_names_which():
    compare = exercises.same_function(lambda x: (np.array([x, 2 * x]), 3.0 * x), lambda: [(1.0,)])
    assert compare(lambda x: [np.array([x, x + x]), x * 3.0], None) is True
    with pytest.raises(exercises.Mismatch, match=r"returned value 2 of 2: expected 3\.0, got 2\.0"):
        compare(lambda x: (np.array([x, 2 * x]), 2.0 * x), None)
    with pytest.raises(exercises.Mismatch, match=r"returned value 1 of 2: expected shape \(2,\), got \(\)"):
        compare(lambda x: (x, 3.0 * x), None)
    with pytest.raises(exercises.Mismatch, match=r"expected 2 returned values \(a tuple\), got \[\[1\. 2\.\]\]"):
        compare(lambda x: (np.array([x, 2 * x]),), None)


def test_a_grid_answer_that_differs_names_how_many_entries_and_the_first_one():
    compare = exercises.same_function(lambda x: x + 1.0, lambda: [(np.zeros((3, 4)),)])
    wrong = lambda x: np.where(np.arange(12).reshape(3, 4) >= 6, x, x + 1.0)  # noqa: E731
    with pytest.raises(exercises.Mismatch, match=r"6 of 12 entries differ, the first at index \(1, 2\): "
                                                 r"expected 1, got 0\."):
        compare(wrong, None)
