"""Checks that apply to every item, the notebooks under ``--nbmake`` included (a conftest in
``tests/`` would not reach ``notebooks/``): an executed notebook's outputs hold no warning and no
traceback. A notebook that passes is kept, outputs and all, in ``build/executed/<fidelity>/`` (the
course website's pages are built from it: ``stlreach_lite.site``); one that fails loses the copy an
earlier run left there."""

import re
from pathlib import Path

import pytest

#: text in a notebook's outputs that a reader should never see: a warning or a traceback
NOISE = re.compile(r"\b[A-Z]\w*Warning\b|Traceback \(most recent call last\)|\bwarnings\.warn\b")


def noisy_outputs(nb) -> list[str]:
    """``"cell N: <line>"`` for every output line of an executed notebook that shows a warning or an
    error (stream text, error outputs, and the plain text of displays)."""
    found = []
    for index, cell in enumerate(nb.cells):
        for output in cell.get("outputs", []):
            if output.get("output_type") == "error":
                found.append(f"cell {index}: {output.get('ename')}: {output.get('evalue')}")
                continue
            text = output.get("text", "") or output.get("data", {}).get("text/plain", "")
            text = "".join(text) if isinstance(text, list) else text
            found += [f"cell {index}: {line.strip()[:200]}" for line in text.splitlines() if NOISE.search(line)]
    return found


def pytest_configure(config):
    """Keep each notebook nbmake executes, so that :func:`pytest_runtest_call` can read its outputs."""
    try:
        from nbmake.nb_run import NotebookRun
    except ImportError:  # nbmake not installed: no notebooks collected
        return
    if getattr(NotebookRun.execute, "keeps_result", False):
        return
    execute = NotebookRun.execute

    def execute_and_keep(self, *args, **kwargs):
        result = execute(self, *args, **kwargs)
        EXECUTED[str(self.filename)] = result.nb
        return result

    execute_and_keep.keeps_result = True
    NotebookRun.execute = execute_and_keep


EXECUTED: dict = {}


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item):
    """A notebook that ran through fails all the same if a cell's output shows a warning or a traceback;
    one that passes is saved for the website, one that fails loses its saved copy."""
    if not getattr(item, "nbmake", False):
        return (yield)
    from stlreach_lite import config, site

    name = Path(item.filename).stem
    try:
        result = yield
        nb = EXECUTED.pop(str(Path(item.config.rootdir) / item.filename), None)
        assert nb is not None, f"nbmake ran {item.filename} but its executed notebook was not kept"
        noise = noisy_outputs(nb)
        assert not noise, f"{item.filename}: warning or error text in the outputs:\n" + "\n".join(noise)
    except BaseException:
        EXECUTED.pop(str(Path(item.config.rootdir) / item.filename), None)
        site.forget_executed(name, config.fidelity())
        raise
    site.save_executed(nb, name, config.fidelity())
    return result
