"""The fidelity switch, the report helper, the widget helper and the notebook pairing."""

import json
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


def as_git_stores(ipynb: Path):
    """The notebook as git stores it: through the nbstripout clean filter where ``make`` configured it
    (so a notebook run and saved in JupyterLab still counts as clean), else the file as it is."""
    return nbformat.reads(git_text(ipynb), as_version=4)


def git_text(ipynb: Path) -> str:
    text = ipynb.read_text()
    try:
        clean = subprocess.run(["git", "config", "--get", "filter.nbstripout.clean"], cwd=ROOT, capture_output=True,
                               text=True).stdout.strip()
        attribute = subprocess.run(["git", "check-attr", "filter", "--", str(ipynb.relative_to(ROOT))], cwd=ROOT,
                                   capture_output=True, text=True).stdout
    except OSError:  # no git: the file is what ships
        clean, attribute = "", ""
    if clean and attribute.strip().endswith(": nbstripout"):
        text = subprocess.run(clean, shell=True, input=text, capture_output=True, text=True, check=True,
                              cwd=ROOT).stdout
    return text


def test_saved_outputs_are_stripped_by_the_git_filter():
    # what JupyterLab's autosave writes after a run: outputs, counts, language_info, widget state
    clean_text = git_text(ROOT / "notebooks" / "01_stl_robustness.ipynb")
    nb = nbformat.reads(clean_text, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            cell.execution_count = 3
            cell.outputs = [nbformat.v4.new_output("stream", name="stdout", text="rho = 0.5\n")]
    nb.metadata["language_info"] = {"name": "python", "version": "3.11.7"}
    nb.metadata["widgets"] = {"application/vnd.jupyter.widget-state+json": {"state": {}}}
    command = [sys.executable, "-m", "nbstripout", "--keep-id", "--extra-keys", "metadata.language_info"]
    stripped = subprocess.run(command, input=nbformat.writes(nb), capture_output=True, text=True, check=True).stdout
    assert stripped == clean_text  # byte for byte what is committed: git status stays clean
    assert (ROOT / ".gitattributes").read_text().count("notebooks/*.ipynb filter=nbstripout") == 1
    assert "--keep-id --extra-keys metadata.language_info" in (ROOT / "Makefile").read_text()


@pytest.mark.parametrize("py", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_pair_in_sync_and_clean(py):
    ipynb = py.with_suffix(".ipynb")
    fix = f"run `jupytext --sync {py.relative_to(ROOT)}` (or `make sync`) and commit both files"
    assert ipynb.exists(), f"{ipynb.name} is missing: {fix}"
    source = jupytext.read(py)
    paired = as_git_stores(ipynb)
    want = [(c.cell_type, c.source) for c in source.cells]
    have = [(c.cell_type, c.source) for c in paired.cells]
    assert have == want, f"{ipynb.name} is out of sync with {py.name}: {fix}"
    for i, cell in enumerate(paired.cells):
        if cell.cell_type == "code":
            assert not cell.outputs and cell.execution_count is None, (
                f"{ipynb.name} cell {i} holds outputs: clear them (`jupyter nbconvert --clear-output "
                f"--inplace {ipynb.relative_to(ROOT)}`) or {fix}"
            )
    allowed = {"kernelspec", "jupytext", "execution"}
    assert set(paired.metadata) <= allowed, f"{ipynb.name} metadata {set(paired.metadata)}"
    # nbmake reads the cell time budget from here, so that no cell meets its default of 5 minutes
    assert 0 < paired.metadata.get("execution", {}).get("timeout", 0) <= 900, f"{ipynb.name}: no cell time budget"


@pytest.mark.parametrize("py", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_opens_with_what_it_reproduces_and_ends_by_checking(py):
    nb = jupytext.read(py)
    first = nb.cells[0]
    assert first.cell_type == "markdown" and "Reproduces" in first.source and "fast" in first.source
    code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    last_code = [c.source for c in nb.cells if c.cell_type == "code"][-1]
    assert "assert " in last_code, f"{py.name} must end by asserting what it reproduces"
    assert "save_figure(" in code and "add_row(" in code


def test_code_and_notebook_sources_pass_ruff():
    import subprocess
    import sys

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
