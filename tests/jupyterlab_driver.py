"""JupyterLab on localhost and a headless Chromium to drive it: the pieces that ``tests/test_browser.py``
and ``scripts/browser_pass.py`` share (not a test module)."""

from __future__ import annotations

import os
import secrets
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = next(filter(None, map(shutil.which, ("chromium", "chromium-browser", "google-chrome"))), None)
CHROMEDRIVER = shutil.which("chromedriver")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def poll(condition, timeout: float, every: float):
    """``condition()``'s first truthy value within ``timeout`` seconds, else ``None``."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = condition()
        if value:
            return value
        time.sleep(every)
    return None


@contextmanager
def jupyterlab_server(tmp: Path, env: dict[str, str] | None = None, args: tuple[str, ...] = ()):
    """A JupyterLab server on 127.0.0.1 serving the repository, with a token, its runtime and workspace
    folders in ``tmp`` and its log in ``tmp / "jupyterlab.log"``: yields ``(base URL, token, log path)``
    and stops it afterwards. ``env`` is added to the environment (whose ``MPLBACKEND`` is dropped, so
    the kernel draws inline figures); ``args`` are more command-line options."""
    port, token = free_port(), secrets.token_hex(16)
    environment = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    environment.setdefault("STLREACH_FIDELITY", "fast")
    environment.update(JUPYTER_RUNTIME_DIR=str(tmp / "runtime"), JUPYTERLAB_WORKSPACES_DIR=str(tmp / "workspaces"),
                       **(env or {}))
    log_path = tmp / "jupyterlab.log"
    with log_path.open("w") as log:
        server = subprocess.Popen(
            [sys.executable, "-m", "jupyter", "lab", "--no-browser", f"--port={port}", "--ip=127.0.0.1",
             f"--ServerApp.token={token}", f"--ServerApp.root_dir={ROOT}", "--LabApp.expose_app_in_browser=True",
             "--LabApp.news_url=None", *args, *(["--allow-root"] if os.geteuid() == 0 else [])],
            cwd=ROOT, env=environment, stdout=log, stderr=subprocess.STDOUT,
        )
        base = f"http://127.0.0.1:{port}"

        def up():
            try:
                with urllib.request.urlopen(f"{base}/api/status?token={token}", timeout=2):
                    return True
            except OSError:
                return server.poll() is not None  # a dead server ends the wait; the check below names it

        try:
            if not poll(up, 120, every=1.0) or server.poll() is not None:
                raise RuntimeError("JupyterLab did not start:\n" + log_path.read_text()[-3000:])
            yield base, token, log_path
        finally:
            server.terminate()
            try:
                server.wait(timeout=30)
            except subprocess.TimeoutExpired:
                server.kill()


@contextmanager
def chromium_driver(script_timeout: float | None = None, logs: bool = False):
    """Debian's Chromium, headless, under selenium's ChromeDriver; quit afterwards. With ``logs`` the
    driver keeps the console's messages (``driver.get_log("browser")``) and the DevTools network
    events (``driver.get_log("performance")``)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--window-size=1400,1000"):
        options.add_argument(flag)
    if logs:
        options.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    if script_timeout is not None:
        driver.set_script_timeout(script_timeout)
    try:
        yield driver
    finally:
        driver.quit()
