"""The fidelity switch, the report helper, the widget helper and the notebook pairing."""

import json
import re
import subprocess
import sys
from pathlib import Path

import jupytext
import matplotlib
import nbformat
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from stlreach_lite import config, report, signals, widgets

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.py"))


def test_fidelity_switch(monkeypatch):
    monkeypatch.delenv(config.FIDELITY_VARIABLE, raising=False)
    assert config.fidelity() == "fast"  # a notebook opened with nothing set runs in minutes
    monkeypatch.setenv(config.FIDELITY_VARIABLE, "paper")
    assert config.fidelity() == "paper" and config.by_fidelity(fast=1, paper=2) == 2
    monkeypatch.setenv(config.FIDELITY_VARIABLE, "slow")
    with pytest.raises(ValueError, match="use one of fast, paper"):
        config.fidelity()


def test_report_rows_replace_and_gather(tmp_path, monkeypatch):
    monkeypatch.setenv(report.FIGURES_DIR_VARIABLE, str(tmp_path))
    report.add_row("01_x", "Fig. 1", "rho", paper="-", ours="1.0")
    report.add_row("01_x", "Fig. 1", "rho", paper="-", ours="2.0", note="a | b")
    report.add_row("02_y", "Fig. 2", "count", paper="3", ours="3")
    rows = json.loads((tmp_path / "rows" / "01_x.json").read_text())["rows"]
    assert len(rows) == 1 and next(iter(rows.values()))["ours"] == "2.0"
    text = report.write_report().read_text()
    assert "| Fig. 1 | rho | - | 2.0 | fast | 01_x | a \\| b |" in text
    assert "| Fig. 2 | count | 3 | 3 |" in text
    assert "older reachability engine" not in text
    stale = json.loads((tmp_path / "rows" / "02_y.json").read_text())
    for row in stale["rows"].values():
        row.pop("engine")  # a row from before engine revisions were recorded
    (tmp_path / "rows" / "02_y.json").write_text(json.dumps(stale))
    assert "(re-run them): 02_y." in report.write_report().read_text()
    # a new run of 01_x (another process) that no longer makes the "rho" row: the row goes
    monkeypatch.setattr(report, "RUN", "a later run")
    report.add_row("01_x", "Fig. 1", "rho at T = 8", paper="-", ours="3.0")
    text = report.write_report().read_text()
    assert "| Fig. 1 | rho at T = 8 | - | 3.0 |" in text and "| Fig. 1 | rho | - |" not in text
    fig = plt.figure()
    assert report.save_figure(fig, "map_1").exists()
    with pytest.raises(ValueError, match="letters, digits"):
        report.save_figure(fig, "../escape")
    plt.close(fig)


def test_fast_outputs_never_land_in_the_paper_folder(monkeypatch):
    monkeypatch.delenv(report.FIGURES_DIR_VARIABLE, raising=False)
    monkeypatch.setenv(config.FIDELITY_VARIABLE, "fast")
    assert report.figures_dir() == ROOT / "paper_figures" / "fast"


def test_live_widget_raises_from_a_broken_callback():
    import ipywidgets

    def broken(x):
        raise RuntimeError(f"broken at {x}")

    with pytest.raises(RuntimeError, match="broken at 1"):
        widgets.live(broken, x=ipywidgets.IntSlider(value=1, min=0, max=3))

    calls = []
    w = widgets.live(lambda x: calls.append(x) or x, x=ipywidgets.IntSlider(value=2, min=0, max=3))
    assert calls[0] == 2 and w.first_result == 2


def test_waypoint_signal_positions_and_velocities():
    sig = signals.waypoint_signal([[0, 0], [2, 0], [2, 1]], [0, 2, 4], dt=0.5)
    assert sig.shape == (9, 4)
    assert sig[2, :2].tolist() == [1.0, 0.0] and sig[2, 2:].tolist() == [1.0, 0.0]
    assert sig[6, :2].tolist() == [2.0, 0.5] and sig[6, 2:].tolist() == [0.0, 0.5]
    with pytest.raises(ValueError, match="increase strictly"):
        signals.waypoint_signal([[0, 0], [1, 1]], [0, 0], dt=0.5)


def test_there_are_notebooks():
    assert NOTEBOOKS, "no notebooks/NN_*.py found"


def test_git_tracks_the_py_sources_and_ignores_their_ipynb_pairs():
    """Outputs JupyterLab saves go into the .ipynb pair, which git ignores: git status stays clean."""
    try:
        tracked = subprocess.run(["git", "ls-files", "notebooks"], cwd=ROOT, capture_output=True, text=True)
    except OSError:
        pytest.skip("git is not installed")
    if tracked.returncode != 0:
        pytest.skip("not a git checkout")
    names = tracked.stdout.split()
    assert not [n for n in names if n.endswith(".ipynb")], f"tracked notebooks with outputs possible: {names}"
    assert {f"notebooks/{py.name}" for py in NOTEBOOKS} <= set(names)
    pair = f"notebooks/{NOTEBOOKS[0].with_suffix('.ipynb').name}"
    ignored = subprocess.run(["git", "check-ignore", "-q", pair], cwd=ROOT)
    assert ignored.returncode == 0, f"{pair} is not ignored by .gitignore"


@pytest.mark.parametrize("py", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_pair_in_sync(py):
    """make writes each .ipynb pair from its .py (the pair may hold outputs from a JupyterLab session)."""
    ipynb = py.with_suffix(".ipynb")
    fix = f"run `make sync` (jupytext --sync {py.relative_to(ROOT)})"
    assert ipynb.exists(), f"{ipynb.name} is missing: {fix}"
    source = jupytext.read(py)
    assert source.metadata["jupytext"]["formats"] == "ipynb,py:percent"
    paired = nbformat.read(ipynb, as_version=4)
    want = [(c.cell_type, c.source) for c in source.cells]
    have = [(c.cell_type, c.source) for c in paired.cells]
    assert have == want, f"{ipynb.name} is out of sync with {py.name}: {fix}"
    allowed = {"kernelspec", "jupytext", "execution"}
    assert set(source.metadata) <= allowed, f"{py.name} metadata {set(source.metadata)}"
    # nbmake reads the cell time budget from here, so that no cell meets its default of 5 minutes
    assert 0 < paired.metadata.get("execution", {}).get("timeout", 0) <= 900, f"{ipynb.name}: no cell time budget"


@pytest.mark.parametrize("py", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_opens_with_its_goal_and_ends_by_reproducing_and_checking(py):
    """A lesson opens with what the student learns and what it builds on; what it reproduces, what it
    needs and how long it takes at each fidelity is the closing "Reproduce the paper" section's."""
    nb = jupytext.read(py)
    first = nb.cells[0]
    assert first.cell_type == "markdown" and "You will learn" in first.source
    assert "Builds on" in first.source or py.name.startswith("01"), f"{py.name}: say what the lesson builds on"
    prose = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
    closing = prose.partition("## Reproduce the paper")[2].lower()
    assert "fidelit" in closing, f"{py.name} must close with 'Reproduce the paper' and its fidelities"
    code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    last_code = [c.source for c in nb.cells if c.cell_type == "code"][-1]
    assert "assert " in last_code, f"{py.name} must end by asserting what it reproduces"
    assert "save_figure(" in code and "add_row(" in code


def test_code_and_notebook_sources_pass_ruff():
    import subprocess

    paths = ["stlreach_lite", "tests", "notebooks", "benchmarks"]
    result = subprocess.run([sys.executable, "-m", "ruff", "check", *paths], cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


def test_jupyterlab_opens_the_py_sources_as_notebooks():
    """make puts jupyter/overrides.json where the environment's JupyterLab reads its default settings:
    a double click on notebooks/*.py opens jupytext's notebook view, not the text editor."""
    from jupyterlab.commands import get_app_dir

    shipped = json.loads((ROOT / "jupyter" / "overrides.json").read_text())
    assert shipped["@jupyterlab/docmanager-extension:plugin"]["defaultViewers"]["python"] == "Jupytext Notebook"
    installed = Path(get_app_dir()) / "settings" / "overrides.json"
    assert installed.exists(), f"{installed} is missing: run make (it installs jupyter/overrides.json)"
    assert json.loads(installed.read_text()) == shipped


def test_the_notebook_output_check_finds_warnings_and_tracebacks_and_passes_clean_outputs():
    import importlib.util

    import nbformat

    spec = importlib.util.spec_from_file_location("root_conftest", Path(__file__).parents[1] / "conftest.py")
    root_conftest = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(root_conftest)
    noisy_outputs = root_conftest.noisy_outputs

    nb = nbformat.v4.new_notebook()
    clean = nbformat.v4.new_code_cell("print(1)")
    clean.outputs = [nbformat.v4.new_output("stream", name="stdout", text="rho = +0.50, a warning-free line\n")]
    warned = nbformat.v4.new_code_cell("x.item()")
    warned.outputs = [nbformat.v4.new_output("stream", name="stderr",
                                             text="/x.py:3: UserWarning: Converting a tensor\n  y = 1\n")]
    failed = nbformat.v4.new_code_cell("1 / 0")
    failed.outputs = [nbformat.v4.new_output("error", ename="ZeroDivisionError", evalue="division by zero",
                                             traceback=[])]
    nb.cells = [clean]
    assert noisy_outputs(nb) == []
    nb.cells = [clean, warned, failed]
    assert noisy_outputs(nb) == ["cell 1: /x.py:3: UserWarning: Converting a tensor",
                                 "cell 2: ZeroDivisionError: division by zero"]


def test_an_xdist_group_runs_on_one_worker(tmp_path):
    # the test run relies on it (tests/conftest.py: each shared tube solved once); pytest-xdist 3.8
    # under pytest 9 dropped the groups silently and split them over the workers
    (tmp_path / "test_groups.py").write_text(
        "import os, pytest\n"
        "@pytest.mark.parametrize('k', range(6))\n"
        "@pytest.mark.xdist_group('together')\n"
        "def test_grouped(k):\n"
        "    print(os.environ['PYTEST_XDIST_WORKER'])\n")
    result = subprocess.run([sys.executable, "-m", "pytest", "-n", "2", "--dist", "loadgroup", "-v", "-p",
                             "no:cacheprovider", str(tmp_path / "test_groups.py")],
                            capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
    workers = set(re.findall(r"\[(gw\d+)\][^\n]*PASSED", result.stdout))
    assert len(workers) == 1, result.stdout


def test_the_package_docstring_maps_every_module():
    import pkgutil

    import stlreach_lite

    modules = {m.name for m in pkgutil.iter_modules(stlreach_lite.__path__) if m.name != "__main__"}
    missing = sorted(m for m in modules if f":mod:`~stlreach_lite.{m}`" not in stlreach_lite.__doc__)
    assert not missing, f"modules the package docstring does not name: {missing}"


@pytest.mark.parametrize("py", NOTEBOOKS, ids=lambda p: p.name)
def test_every_exercise_cell_shows_its_verdict(py):
    """A cell that checks an exercise ends with the check (or the name its verdict was kept in), so that the
    verdict is what the cell shows: a print after it would hide it, and the browser pass reads it there."""
    import re

    for cell in jupytext.read(py).cells:
        if cell.cell_type != "code" or "exercises.check(" not in cell.source:
            continue
        lines = [line for line in cell.source.strip().splitlines() if line.strip() and not line.startswith("#")]
        kept = re.match(r"(\w+)\s*=\s*exercises\.check\(", lines[-2]) if len(lines) > 1 else None
        assert lines[-1].startswith("exercises.check(") or (kept and lines[-1].strip() == kept[1]), \
            f"{py.name}: a cell checking an exercise ends with {lines[-1]!r}"
