"""The README's code runs as written (at the fast fidelity, on the tubes and networks the other tests
and notebooks share through the cache)."""

import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

README = Path(__file__).resolve().parents[1] / "README.md"


def blocks(heading: str) -> list[str]:
    section = README.read_text().split(f"## {heading}", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


def test_the_library_in_one_screen_runs():
    namespace: dict = {}
    for code in blocks("The library in one screen"):
        exec(compile(code, "README.md", "exec"), namespace)
    assert namespace["rho"] < 0 and namespace["plan"].feasible
    assert namespace["moved"].regions["O"].extent == (4.0, 6.0, 3.5, 5.5)


def test_how_a_spec_is_solved_runs():
    namespace: dict = {}
    for code in blocks("How a spec is solved"):
        exec(compile(code, "README.md", "exec"), namespace)
    assert namespace["tube"].values.shape[0] > 1


def test_your_own_map_and_spec_runs():
    namespace: dict = {}
    for code in blocks("Your own map and spec"):
        exec(compile(code, "README.md", "exec"), namespace)
    assert namespace["tube"].value(namespace["start"]) < 0
    assert namespace["plan"].feasible and namespace["run"].success and namespace["run"].rho >= 0
    line = namespace["monitor"].remaining(namespace["sc"], namespace["sc"].spec(), namespace["run"].times,
                                          namespace["run"].states, namespace["stages"])
    assert line.verdicts[0] == "certified" and line.phases[-1] == "done" and line.verdicts[-1] == "certified"
