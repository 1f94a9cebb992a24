"""Notebook 09 as a student meets it: JupyterLab on localhost, driven headless by a real Chromium.

The test opens ``notebooks/09_runtime_monitor.py`` (a double click opens it as a notebook), runs
its imports and the section of the moving-obstacle view (the family's weights ship, so these cells
solve nothing; ``pytest --nbmake`` runs every cell of the notebook, and ``scripts/browser_pass.py``
every cell of every notebook in JupyterLab), moves the obstacle's ``O dx`` slider a few steps, waits
for each new picture, saves the notebook and checks that ``git status`` shows neither file of the pair
as changed (the .py is saved without outputs; the .ipynb that holds them is ignored by git).
Screenshots before and after the moves are kept in ``build/browser/``, with the page's own times
from each key press to the new picture (``09_redraw_ms.txt``: a record, not a pass mark). It skips,
saying why, where no Chromium and ChromeDriver are installed (``.ci/run`` installs Debian's
``chromium`` and ``chromium-driver``).
"""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

import pytest
from jupyterlab_driver import CHROMEDRIVER, CHROMIUM, ROOT, chromium_driver, jupyterlab_server, poll

NOTEBOOK = Path("notebooks") / "09_runtime_monitor.py"
SCREENSHOTS = ROOT / "build" / "browser"
SLIDER = "O dx [m]"
MOVES = 6
SECTION = "A network that knows where the obstacle is"  # the heading of the section that is run
VIEW_CELL = "MovingRegionView("  # the code cell that shows the view ends it
RUN_TIMEOUT = 300  # seconds for the cells run (about 20 s on 2 cores)
REDRAW_TIMEOUT = 60


pytestmark = pytest.mark.skipif(
    not (CHROMIUM and CHROMEDRIVER),
    reason="no Chromium and ChromeDriver on this machine (Debian: apt-get install chromium chromium-driver; "
           ".ci/run installs them)",
)

# JavaScript run in the page; JupyterLab exposes its application object as window.jupyterapp
# (LabApp.expose_app_in_browser), the notebook panel is the shell's current widget.
NOTEBOOK_STATE = """
const panel = window.jupyterapp && window.jupyterapp.shell.currentWidget;
if (!panel || !panel.sessionContext || !panel.content || !panel.content.widgets) { return null; }
const kernel = panel.sessionContext.session && panel.sessionContext.session.kernel;
const code = panel.content.widgets.filter(cell => cell.model.type === 'code');
const errors = [];
for (const cell of code) {
  for (const out of cell.model.outputs.toJSON()) {
    if (out.output_type === 'error') { errors.push(out.ename + ': ' + out.evalue); }
  }
}
return {notebook: panel.node.classList.contains('jp-NotebookPanel'), path: panel.context.path,
        kernel: kernel ? kernel.status : 'none', cells: code.length,
        executed: code.filter(cell => cell.model.executionCount !== null).length,
        errors: errors, dirty: panel.context.model.dirty};
"""

# The indices (among all cells) of the first code cell and of the code cells from the markdown cell
# holding arguments[0] to the first code cell holding arguments[1], inclusive.
CELLS_TO_RUN = """
const widgets = window.jupyterapp.shell.currentWidget.content.widgets;
const source = cell => cell.model.sharedModel.getSource();
const picked = [widgets.findIndex(cell => cell.model.type === 'code')];
const start = widgets.findIndex(cell => cell.model.type === 'markdown' && source(cell).includes(arguments[0]));
if (start < 0) { return null; }
for (let i = start + 1; i < widgets.length; i++) {
  if (widgets[i].model.type !== 'code') { continue; }
  picked.push(i);
  if (source(widgets[i]).includes(arguments[1])) { return picked; }
}
return null;
"""

# Run the cell at arguments[0] (it becomes the active cell); returns at once.
RUN_CELL = """
const panel = window.jupyterapp.shell.currentWidget;
panel.content.activeCellIndex = arguments[0];
window.jupyterapp.commands.execute('notebook:run-cell');
"""

CELL_EXECUTED = """
const cell = window.jupyterapp.shell.currentWidget.content.widgets[arguments[0]];
return cell.model.executionCount !== null;
"""

# The moving-obstacle view: the VBox around the slider holds the picture (an ipywidgets Image). Each
# key press on the slider and each new picture (its src, then decoded and painted) is stamped with
# the page's clock.
WATCH_REDRAWS = """
const slider = arguments[0], image = arguments[1];
window.stlreachKeys = []; window.stlreachPictures = [];
slider.addEventListener('keydown', () => window.stlreachKeys.push(performance.now()), true);
new MutationObserver(() => {
  const picture = {src: performance.now()};
  window.stlreachPictures.push(picture);
  image.decode().then(() => requestAnimationFrame(() => { picture.painted = performance.now(); }));
}).observe(image, {attributes: true, attributeFilter: ['src']});
"""


def wait_for(condition, timeout: float, what: str, every: float = 1.0):
    """Poll ``condition()`` until it returns something truthy; fail naming ``what`` after ``timeout`` s."""
    value = poll(condition, timeout, every)
    if not value:
        pytest.fail(f"timed out after {timeout:.0f} s waiting for {what}")
    return value


@pytest.fixture
def jupyterlab(tmp_path):
    """A JupyterLab server on the repository, with a token, and its URL; stopped afterwards."""
    with jupyterlab_server(tmp_path, env={"STLREACH_FIDELITY": "fast"}) as (base, token, _):
        yield base, token


@pytest.fixture
def chromium():
    with chromium_driver() as driver:
        yield driver


class NotebookPair(list):
    """Notebook 09's ``.py`` and ``.ipynb``, with their bytes before the test and after its save."""

    def __init__(self, paths: list[Path]):
        super().__init__(paths)
        self.before = {path: path.read_bytes() for path in paths}
        self.after_save: dict[Path, bytes] = {}

    def record_save(self) -> None:
        self.after_save = {path: path.read_bytes() for path in self}


@pytest.fixture
def pair_restored():
    """Notebook 09's pair as it was before the test, written back afterwards (saving in JupyterLab
    puts this run's outputs into the .ipynb, which git ignores). A file that changed after the test's
    own save was edited by someone else meanwhile: it is left as it is, not overwritten."""
    pair = NotebookPair([ROOT / NOTEBOOK, (ROOT / NOTEBOOK).with_suffix(".ipynb")])
    yield pair
    for path, data in pair.before.items():
        now = path.read_bytes()
        if now != data and now == pair.after_save.get(path, data):
            path.write_bytes(data)


def git_changes(paths: list[Path]) -> str | None:
    """``git status --porcelain`` of ``paths``, or ``None`` outside a git checkout."""
    try:
        inside = subprocess.run(["git", "rev-parse", "--is-inside-work-tree"], cwd=ROOT, capture_output=True,
                                text=True)
    except OSError:
        return None
    if inside.stdout.strip() != "true":
        return None
    return subprocess.run(["git", "status", "--porcelain", "--", *map(str, paths)], cwd=ROOT, capture_output=True,
                          text=True, check=True).stdout


def test_notebook_09_opens_in_jupyterlab_and_its_obstacle_slider_redraws(jupyterlab, chromium, pair_restored):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    base, token = jupyterlab
    driver = chromium
    changes_before = git_changes(pair_restored)
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    driver.get(f"{base}/lab/tree/{NOTEBOOK.as_posix()}?token={token}")

    state = wait_for(lambda: (s := driver.execute_script(NOTEBOOK_STATE)) and s["kernel"] == "idle" and s, 180,
                     "the notebook to open with an idle kernel")
    assert state["notebook"], f"{NOTEBOOK} opened, but not as a notebook: {state}"
    assert state["path"] == NOTEBOOK.as_posix()

    cells = driver.execute_script(CELLS_TO_RUN, SECTION, VIEW_CELL)
    assert cells and len(cells) >= 3, f"no section {SECTION!r} ending in a cell with {VIEW_CELL!r} in {NOTEBOOK}"
    end = time.monotonic() + RUN_TIMEOUT
    for index in cells:
        driver.execute_script(RUN_CELL, index)

        def finished(index=index):
            s = driver.execute_script(NOTEBOOK_STATE)
            if s["errors"]:
                pytest.fail(f"a cell raised in JupyterLab: {s['errors']}")
            return driver.execute_script(CELL_EXECUTED, index) and s["kernel"] == "idle"

        wait_for(finished, max(end - time.monotonic(), 1), f"cell {index} to run", every=0.5)

    slider = driver.find_element(
        By.XPATH, f"//div[contains(@class, 'widget-slider')][.//label[normalize-space() = '{SLIDER}']]")
    view = slider.find_element(By.XPATH, "ancestor::div[contains(@class, 'widget-vbox')][1]")
    image = view.find_element(By.CSS_SELECTOR, "img")
    readout = slider.find_element(By.CSS_SELECTOR, ".widget-readout")
    handle = slider.find_element(By.CSS_SELECTOR, ".noUi-handle")
    driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", view)
    driver.save_screenshot(str(SCREENSHOTS / "09_before_slider.png"))
    driver.execute_script(WATCH_REDRAWS, handle, image)
    start_value = float(readout.text)
    for move in range(MOVES):
        before = image.get_attribute("src")
        handle.send_keys(Keys.ARROW_RIGHT)
        wait_for(lambda before=before: image.get_attribute("src") != before, REDRAW_TIMEOUT,
                 f"a new picture after move {move + 1} of the {SLIDER!r} slider", every=0.05)
        time.sleep(0.3)  # the next key press comes once this picture is painted
    assert float(readout.text) == pytest.approx(start_value + MOVES * 0.05)
    keys = driver.execute_script("return window.stlreachKeys;")
    pictures = driver.execute_script("return window.stlreachPictures;")
    assert len(keys) == MOVES and len(pictures) >= MOVES, (keys, pictures)
    painted = [next(p.get("painted", float("nan")) for p in pictures if p["src"] > k) - k for k in keys]
    (SCREENSHOTS / "09_redraw_ms.txt").write_text(
        "key press to painted picture, page clock (ms): " + ", ".join(f"{ms:.0f}" for ms in painted) + "\n")
    driver.save_screenshot(str(SCREENSHOTS / "09_after_slider.png"))
    assert not driver.execute_script(NOTEBOOK_STATE)["errors"]

    driver.execute_script("window.jupyterapp.commands.execute('docmanager:save');")
    wait_for(lambda: not driver.execute_script(NOTEBOOK_STATE)["dirty"], 60, "the notebook to be saved")
    pair_restored.record_save()
    saved = pair_restored[1].read_text()
    assert '"outputs": [\n' in saved and '"output_type"' in saved, "the save wrote no outputs to the .ipynb"
    changes = git_changes(pair_restored)
    if changes is not None:  # saving changed neither file as git sees them
        assert changes == changes_before, f"git status after saving in JupyterLab:\n{changes}"
