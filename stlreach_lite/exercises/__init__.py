"""Exercises that check themselves: ``exercises.check("01.3", answer)`` says right or wrong.

Each notebook's exercises are registered in the module of this package named after the notebook
(``stl_robustness`` for notebook 01, and so on). An exercise holds

- its **key**, re-derived by a function of the library when it is checked (never a copied number),
- a **comparison** of the student's answer with the key (exact, within a tolerance, one of a set),
- a **hint** shown when the answer is wrong, and an **explanation** shown when it is right,
- one or more plausible **wrong answers**, which the test suite feeds to :func:`check` to show that
  the check can fail (and :func:`solution` to show that it can pass).

In a notebook an exercise is a cell the student edits::

    answer = ...   # replace ... with your answer
    exercises.check("01.3", answer)

``...`` (the placeholder) is "not answered yet": the check says so and passes nothing. The
verdict prints as one line in a notebook and is also returned (``verdict.correct``).

A **Build it** exercise takes a function instead of a value (:func:`register_function`): the
student writes the method's core with a given signature, and the check calls it on fixed cases and
on random ones the student does not see, compares each result with the library's within a
tolerance, and on the first mismatch says which input, what was expected and what came back::

    def robustness_eventually(rho, a, b):
        raise NotImplementedError   # replace with your few lines
    exercises.check("01.1", robustness_eventually)

A function that still raises ``NotImplementedError`` (or returns ``...``) is "not answered yet".
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

#: the notebook modules that register exercises, in reading order
LESSONS = ("stl_robustness", "reachable_sets", "conflict_example", "mra_ordering", "hj_solving",
           "penalized_network", "milp_planning", "mpc_runtime_assurance", "runtime_monitor", "own_map")


@dataclass(frozen=True)
class Exercise:
    """One checked exercise: ``key()`` computes the answer, ``compare(answer, key)`` judges one."""

    id: str
    question: str
    key: Callable[..., object]
    compare: Callable[[object, object], bool]
    hint: str
    explanation: str
    wrong: tuple = ()
    takes_function: bool = False  # a Build it exercise: the answer is a function


@dataclass(frozen=True)
class Verdict:
    exercise: str
    correct: bool | None  # None: not answered yet
    message: str

    def __bool__(self) -> bool:
        return bool(self.correct)

    def __str__(self) -> str:
        mark = {True: "Right", False: "Not yet", None: "Not answered yet"}[self.correct]
        return f"[{self.exercise}] {mark}: {self.message}"

    def _repr_markdown_(self) -> str:
        colour = {True: "green", False: "#b22222", None: "gray"}[self.correct]
        mark = {True: "✔ Right", False: "✘ Not yet", None: "… Not answered yet"}[self.correct]
        return f"<span style='color:{colour}'>**[{self.exercise}] {mark}**</span>: {self.message}"

    def __repr__(self) -> str:
        return str(self)


_REGISTRY: dict[str, Exercise] = {}


class NotAnswered(Exception):
    """Raised by a comparison that finds the placeholder ``...`` inside an answer (a function that
    still returns ``...``)."""


class Mismatch(Exception):
    """Raised by a comparison that can say where the answer went wrong (a function's first failing
    case, what was expected and what it returned); the verdict shows the message before the hint."""


def register(id: str, question: str, key: Callable[..., object], compare: Callable[[object, object], bool],
             hint: str, explanation: str, wrong: tuple = (), takes_function: bool = False) -> Exercise:
    """Add an exercise (called by the lesson modules of this package at import)."""
    if id in _REGISTRY:
        raise ValueError(f"exercise {id!r} is registered twice")
    if not wrong:
        raise ValueError(f"exercise {id!r} needs at least one plausible wrong answer, for the tests")
    hint = hint[:1].upper() + hint[1:]  # it follows a full stop in a verdict
    exercise = _REGISTRY[id] = Exercise(id, question, key, compare, hint, explanation, tuple(wrong),
                                        takes_function)
    return exercise


def all_exercises() -> dict[str, Exercise]:
    """Every registered exercise by id, the lesson modules imported."""
    for lesson in LESSONS:
        importlib.import_module(f"{__name__}.{lesson}")
    return dict(sorted(_REGISTRY.items()))


def get(id: str) -> Exercise:
    exercises = all_exercises()
    if id not in exercises:
        raise KeyError(f"no exercise {id!r}; known: {', '.join(exercises)}")
    return exercises[id]


def solution(id: str) -> object:
    """The key of exercise ``id``, computed now (a teacher's answer sheet, and the tests')."""
    return get(id).key()


NOT_ANSWERED = "replace `...` (or a function's `raise NotImplementedError`) with your answer and run the cell again."


def check(id: str, answer: object) -> Verdict:
    """Judge ``answer`` to exercise ``id``. Prints nothing itself: the returned verdict shows as the
    cell's output."""
    exercise = get(id)
    if answer is Ellipsis:
        return Verdict(id, None, NOT_ANSWERED)
    key = exercise.key()
    try:
        correct = bool(exercise.compare(answer, key))
    except NotAnswered:
        return Verdict(id, None, NOT_ANSWERED)
    except Mismatch as mismatch:
        return Verdict(id, False, f"{mismatch} {exercise.hint}")
    except (TypeError, ValueError) as error:  # an answer of the wrong kind is a wrong answer, said why
        return Verdict(id, False, f"could not compare your answer ({error}). {exercise.hint}")
    return Verdict(id, True, exercise.explanation) if correct else Verdict(id, False, exercise.hint)


# comparisons the lessons share ---------------------------------------------------------------

def close_to(tolerance: float, relative: bool = False) -> Callable[[object, object], bool]:
    """A number within ``tolerance`` of the key (a fraction of it when ``relative``)."""
    def compare(answer, key) -> bool:
        answer, key = float(answer), float(key)
        return abs(answer - key) <= tolerance * (abs(key) if relative else 1.0)
    return compare


def same_text(answer, key) -> bool:
    """The same words, ignoring case and spaces (``"G !O"`` is ``"g!o"``)."""
    def norm(text: object) -> str:
        return "".join(str(text).split()).lower()
    return norm(answer) == norm(key)


def equal(answer, key) -> bool:
    return answer == key


def one_of(*options: str) -> Callable[[object, object], bool]:
    """The answer names one of ``options`` (see :func:`same_text`) and it is the key."""
    def compare(answer, key) -> bool:
        if not any(same_text(answer, option) for option in options):
            raise ValueError(f"answer one of {', '.join(repr(o) for o in options)}")
        return same_text(answer, key)
    return compare


def same_set(answer, key) -> bool:
    """The same elements, in any order."""
    return set(answer) == set(key)


# exercises that take a function ---------------------------------------------------------------

def _short(value: object) -> str:
    """A value as one short line for a verdict."""
    try:
        text = np.array2string(np.asarray(value), precision=4, threshold=12, max_line_width=10_000) \
            if isinstance(value, (np.ndarray, list, tuple)) else repr(value)
    except ValueError:  # a ragged tuple (an array and a number): each part on its own
        text = "(" + ", ".join(_short(part) for part in value) + ")"
    return text if len(text) <= 160 else text[:157] + "..."


def same_function(reference: Callable, cases: Callable[[], Sequence[tuple]], atol: float = 1e-6,
                  rtol: float = 0.0, describe: Callable[[tuple], str] | None = None
                  ) -> Callable[[object, object], bool]:
    """A comparison for a function answer: ``answer(*case)`` close to ``reference(*case)`` for every
    case of ``cases()`` (fixed ones and random ones, drawn with a fixed seed), elementwise within
    ``atol + rtol |expected|``. Raises :class:`Mismatch` at the first case that differs (or raises,
    or returns the wrong shape), :class:`NotAnswered` for a function still raising
    ``NotImplementedError`` or returning ``...``. ``describe(case)`` names a case in the message. A
    reference that returns a tuple asks for a tuple of as many values, each compared on its own."""
    def compare(answer, key) -> bool:
        if not callable(answer):
            raise ValueError("pass the function itself (its name, without calling it)")
        for n, case in enumerate(cases(), start=1):
            name = describe(case) if describe else ", ".join(_short(arg) for arg in case)
            expected = reference(*case)
            try:
                got = answer(*case)
            except NotImplementedError:
                raise NotAnswered from None
            except Exception as error:  # the student's code: any error is a wrong answer, said where
                raise Mismatch(f"case {n} ({name}): your function raised {type(error).__name__}: {error}.") \
                    from None
            if got is Ellipsis or got is None:
                if got is None:
                    raise Mismatch(f"case {n} ({name}): your function returned None (a missing `return`?).")
                raise NotAnswered
            where = f"case {n} ({name})"
            if isinstance(expected, tuple):  # several returned values (e.g. errors and an order): each judged alone
                if not isinstance(got, (tuple, list)) or len(got) != len(expected):
                    raise Mismatch(f"{where}: expected {len(expected)} returned values (a tuple), got {_short(got)}.")
                for k, (expected_part, got_part) in enumerate(zip(expected, got), start=1):
                    same_value(f"{where}, returned value {k} of {len(expected)}", expected_part, got_part)
            else:
                same_value(where, expected, got)
        return True

    def same_value(where: str, expected, got) -> None:
        if isinstance(expected, str):  # a verdict in words: the same words
            if got != expected:
                raise Mismatch(f"{where}: expected {expected!r}, got {_short(got)}.")
            return
        got_array, expected_array = np.asarray(got, dtype=float), np.asarray(expected, dtype=float)
        if got_array.shape != expected_array.shape:
            raise Mismatch(f"{where}: expected shape {expected_array.shape}, got {got_array.shape}.")
        close = np.isclose(got_array, expected_array, atol=atol, rtol=rtol, equal_nan=True)
        if not np.all(close) and close.ndim > 1:  # a grid of values: where it first differs, not the whole
            first = tuple(int(i) for i in np.argwhere(~close)[0])
            raise Mismatch(f"{where}: {int((~close).sum())} of {close.size} entries differ, the first "
                           f"at index {first}: expected {expected_array[first]:.6g}, got {got_array[first]:.6g}.")
        if not np.all(close):
            raise Mismatch(f"{where}: expected {_short(expected)}, got {_short(got)}.")
    return compare


def register_function(id: str, question: str, solution: Callable, reference: Callable,
                      cases: Callable[[], Sequence[tuple]], hint: str, explanation: str, wrong: tuple,
                      atol: float = 1e-6, rtol: float = 0.0,
                      describe: Callable[[tuple], str] | None = None) -> Exercise:
    """Add a Build it exercise: the answer is a function, judged by :func:`same_function` against
    ``reference``, the library's own computation (``stl.robustness``, hj-reachability, the MILP).
    ``solution`` is a teacher's from-scratch answer in a few lines (what :func:`solution` returns, so
    the tests check it against the library too); ``wrong`` holds plausible wrong functions (an
    off-by-one window, a max for a min, the wrong sign of a penalty)."""
    if not callable(solution) or not all(callable(w) for w in wrong):
        raise ValueError(f"exercise {id!r}: its solution and wrong answers must be functions")
    return register(id, question, key=lambda: solution,
                    compare=same_function(reference, cases, atol, rtol, describe),
                    hint=hint, explanation=explanation, wrong=wrong, takes_function=True)
