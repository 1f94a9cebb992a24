"""Notebook 07 as a student meets it: JupyterLab on localhost, driven headless by a real Chromium.

The test opens ``notebooks/07_mpc_runtime_assurance.py`` (a double click opens it as a notebook),
runs every cell, moves the obstacle's ``O shift x`` slider one step, waits for the figure to be
redrawn, saves the notebook and checks that ``git status`` shows neither file of the pair as
changed (the .py is saved without outputs; the .ipynb that holds them is ignored by git).
Screenshots before and after the move are kept in ``build/browser/``. It skips, saying why,
where no Chromium and ChromeDriver are installed (``.ci/run`` installs Debian's ``chromium`` and
``chromium-driver``).
"""

from __future__ import annotations

import os
import secrets
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK = Path("notebooks") / "07_mpc_runtime_assurance.py"
SCREENSHOTS = ROOT / "build" / "browser"
SLIDER = "O shift x [m]"
RUN_TIMEOUT = 900  # seconds for every cell (about 3 minutes at the fast fidelity on an idle machine)
REDRAW_TIMEOUT = 180

CHROMIUM = next(filter(None, map(shutil.which, ("chromium", "chromium-browser", "google-chrome"))), None)
CHROMEDRIVER = shutil.which("chromedriver")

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

INTERACTIVE_IMAGE = """
const label = [...document.querySelectorAll('.widget-interact label.widget-label')]
  .find(node => node.textContent.trim() === arguments[0]);
if (!label) { return null; }
const image = label.closest('.widget-interact').querySelector('.widget-output img');
return image ? image.getAttribute('src') : '';
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(condition, timeout: float, what: str, every: float = 1.0):
    """Poll ``condition()`` until it returns something truthy; fail naming ``what`` after ``timeout`` s."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = condition()
        if value:
            return value
        time.sleep(every)
    pytest.fail(f"timed out after {timeout:.0f} s waiting for {what}")


@pytest.fixture
def jupyterlab(tmp_path):
    """A JupyterLab server on the repository, with a token, and its URL; stopped afterwards."""
    port, token = free_port(), secrets.token_hex(16)
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}  # the kernel draws inline figures
    env.update(STLREACH_FIDELITY="fast", JUPYTER_RUNTIME_DIR=str(tmp_path / "runtime"),
               JUPYTERLAB_WORKSPACES_DIR=str(tmp_path / "workspaces"))
    log = (tmp_path / "jupyterlab.log").open("w")
    server = subprocess.Popen(
        [sys.executable, "-m", "jupyter", "lab", "--no-browser", f"--port={port}", "--ip=127.0.0.1",
         f"--ServerApp.token={token}", f"--ServerApp.root_dir={ROOT}", "--LabApp.expose_app_in_browser=True",
         "--LabApp.news_url=None", *(["--allow-root"] if os.geteuid() == 0 else [])],
        cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT,
    )
    base = f"http://127.0.0.1:{port}"

    def up():
        try:
            with urllib.request.urlopen(f"{base}/api/status?token={token}", timeout=2):
                return True
        except OSError:
            return server.poll() is not None  # a dead server ends the wait; the check below names it

    wait_for(up, 120, "JupyterLab to start")
    assert server.poll() is None, (tmp_path / "jupyterlab.log").read_text()
    yield base, token
    server.terminate()
    try:
        server.wait(timeout=30)
    except subprocess.TimeoutExpired:
        server.kill()
    log.close()


@pytest.fixture
def chromium():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--window-size=1400,1000"):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    yield driver
    driver.quit()


@pytest.fixture
def pair_restored():
    """Notebook 07's pair as it was before the test, written back afterwards (saving in JupyterLab
    puts this run's outputs into the .ipynb, which git ignores)."""
    paths = [ROOT / NOTEBOOK, (ROOT / NOTEBOOK).with_suffix(".ipynb")]
    saved = {path: path.read_bytes() for path in paths}
    yield paths
    for path, data in saved.items():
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


def test_notebook_07_runs_in_jupyterlab_and_its_obstacle_slider_redraws(jupyterlab, chromium, pair_restored):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    base, token = jupyterlab
    driver = chromium
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    driver.get(f"{base}/lab/tree/{NOTEBOOK.as_posix()}?token={token}")

    state = wait_for(lambda: (s := driver.execute_script(NOTEBOOK_STATE)) and s["kernel"] == "idle" and s, 180,
                     "the notebook to open with an idle kernel")
    assert state["notebook"], f"{NOTEBOOK} opened, but not as a notebook: {state}"
    assert state["path"] == NOTEBOOK.as_posix()

    driver.execute_script("window.jupyterapp.commands.execute('notebook:run-all-cells');")

    def finished():
        s = driver.execute_script(NOTEBOOK_STATE)
        if s["errors"]:
            pytest.fail(f"a cell raised in JupyterLab: {s['errors']}")
        return s["executed"] == s["cells"] and s["kernel"] == "idle" and s

    wait_for(finished, RUN_TIMEOUT, "every cell to run", every=2.0)

    before = driver.execute_script(INTERACTIVE_IMAGE, SLIDER)
    assert before, f"no figure under the slider {SLIDER!r}"
    slider = driver.find_element(
        By.XPATH, f"//div[contains(@class, 'widget-slider')][.//label[normalize-space() = '{SLIDER}']]")
    readout = slider.find_element(By.CSS_SELECTOR, ".widget-readout")
    driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", slider)
    driver.save_screenshot(str(SCREENSHOTS / "07_before_slider.png"))
    start_value = float(readout.text)
    slider.find_element(By.CSS_SELECTOR, ".noUi-handle").send_keys(Keys.ARROW_RIGHT)
    wait_for(lambda: float(readout.text) != start_value, 30, f"the {SLIDER!r} slider to move")
    after = wait_for(lambda: (src := driver.execute_script(INTERACTIVE_IMAGE, SLIDER)) and src != before and src,
                     REDRAW_TIMEOUT, "the figure to be redrawn after the slider moved")
    assert after != before
    assert float(readout.text) == pytest.approx(start_value + 0.25)
    figure = slider.find_element(By.XPATH, "ancestor::div[contains(@class, 'widget-interact')]"
                                           "//div[contains(@class, 'widget-output')]//img")
    driver.execute_script("arguments[0].scrollIntoView({block: 'end'});", figure)
    driver.save_screenshot(str(SCREENSHOTS / "07_after_slider.png"))
    assert not driver.execute_script(NOTEBOOK_STATE)["errors"]

    driver.execute_script("window.jupyterapp.commands.execute('docmanager:save');")
    wait_for(lambda: not driver.execute_script(NOTEBOOK_STATE)["dirty"], 60, "the notebook to be saved")
    saved = pair_restored[1].read_text()
    assert '"outputs": [\n' in saved and '"output_type"' in saved, "the save wrote no outputs to the .ipynb"
    changes = git_changes(pair_restored)
    if changes is not None:
        assert changes == "", f"git status after saving in JupyterLab:\n{changes}"
