"""The course website (``make site``), built from the fast outputs this test run made and opened page by
page in headless Chromium.

``make test`` runs pytest twice: first the unit tests and the notebooks (the conftest keeps each
notebook that passes in ``build/executed/fast/``), then this file with ``STLREACH_SITE_CHECK=required``,
which fails where a lesson has no executed notebook or one made from cells its source no longer has (a
check that skipped would pass silently). Run alone (``pytest tests/test_site.py``) it builds from whatever the last run
left, and skips where no lesson was ever executed. The site it builds goes to ``build/site-check/site/``
(``make site``'s ``build/site/`` is left alone) with one screenshot per page beside it. Without Chromium and
ChromeDriver the browser's test skips, like ``test_browser.py``; the checks of the built files still run.

On every page: no image is broken, every link inside the site leads to a file and an anchor that
exist, the math is typeset (MathJax's elements, none of its error boxes), the console shows no error,
and no request leaves the site (Chromium's network events); the search page, asked for a word, lists
pages. The built HTML and CSS hold no URL of a script, style, image or font outside it.
"""

from __future__ import annotations

import json
import os
import re
import time
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest
from jupyterlab_driver import CHROMEDRIVER, CHROMIUM, ROOT, chromium_driver, poll

from stlreach_lite import site

CHECK = ROOT / "build" / "site-check"
SITE = CHECK / "site"
REQUIRED = os.environ.get("STLREACH_SITE_CHECK") == "required"
#: the test run's outputs: fast (a paper run's outputs would be older than this run's edits)
FIDELITIES = ("fast",)
PAGE_TIMEOUT = 30
SEARCHED = "robustness"  # the search page is opened with this query: each lesson names it
SEARCH_RESULTS = "return document.querySelectorAll('#search-results li').length"

# a page's state once loaded: its images, its links, MathJax's typesetting, the slider notes
PAGE_STATE = """
const done = arguments[arguments.length - 1];
const typeset = (window.MathJax && MathJax.startup && MathJax.startup.promise) || Promise.resolve();
typeset.then(() => {
  const images = Array.from(document.images);
  done({
    images: images.map(img => ({src: img.src, ok: img.complete && img.naturalWidth > 0})),
    links: Array.from(document.querySelectorAll('a[href]')).map(a => a.href),
    math_sources: document.querySelectorAll('.math, mjx-container').length,
    typeset: document.querySelectorAll('mjx-container').length,
    math_errors: Array.from(document.querySelectorAll('mjx-merror')).map(e => e.textContent).slice(0, 5),
    mathjax: !!window.MathJax,
    notes: Array.from(document.querySelectorAll('.slider-note')).map(note => {
      const area = note.closest('.cell_output') || note.parentElement;
      return !!(area && area.querySelector('img'));
    }),
  });
}).catch(error => done({error: String(error)}));
"""

# an external resource in the built files: a script, style, image or font with a URL of its own
EXTERNAL_IN_HTML = re.compile(r"""<(?:script|link|img|source|iframe)\b[^>]*\b(?:src|href)\s*=\s*["']\s*"""
                              r"""(?:https?:)?//""", re.IGNORECASE)
EXTERNAL_IN_CSS = re.compile(r"""(?:url\(\s*["']?|@import\s+["'])\s*(?:https?:)?//""", re.IGNORECASE)


def lesson_problems() -> list[str]:
    """What stands between the test run's outputs and a site of every lesson: one line per lesson
    that has no executed notebook of the fast fidelity, or one made from other cells than its source's."""
    problems = []
    for lesson in site.lessons(ROOT, FIDELITIES):
        source = ROOT / "notebooks" / f"{lesson.name}.py"
        if lesson.executed is None:
            problems.append(f"{lesson.name}: no executed notebook in {site.executed_dir('fast', ROOT)}")
        elif lesson.stale:
            problems.append(f"{lesson.name}: its executed notebook's cells are not those of {source.name} now")
    return problems


@pytest.fixture(scope="module")
def built():
    """The site built from the fast outputs, and the seconds the build took."""
    problems = lesson_problems()
    if problems and REQUIRED:
        pytest.fail("make test's notebooks left no usable outputs for the site:\n" + "\n".join(problems))
    if len(problems) == len(site.lessons(ROOT)):
        pytest.skip("no lesson was executed yet (make test executes them, then runs this file)")
    start = time.perf_counter()
    index = site.build(SITE, ROOT, fidelities=FIDELITIES)
    seconds = time.perf_counter() - start
    return index, seconds, problems


def site_pages(root: Path) -> list[Path]:
    return sorted(p for p in root.rglob("*.html") if not p.relative_to(root).parts[0].startswith("_"))


def test_built_files_load_nothing_from_outside(built):
    index, _, _ = built
    found = []
    for path in index.parent.rglob("*"):
        if path.suffix in (".html", ".css"):
            text = path.read_text(errors="replace")
            pattern = EXTERNAL_IN_HTML if path.suffix == ".html" else EXTERNAL_IN_CSS
            found += [f"{path.relative_to(index.parent)}: ...{text[m.start():m.end() + 60]}"
                      for m in pattern.finditer(text)]
    assert not found, "resources from outside the site:\n" + "\n".join(found[:20])


def test_pages_say_their_fidelity_and_split_the_report(built):
    """Every lesson page names its fidelity and links its source; the report has its two parts, with
    every row of paper_figures/ in exactly one of them."""
    index, _, problems = built
    root = index.parent
    for lesson in site.lessons(ROOT, FIDELITIES):
        page = (root / "lessons" / f"{lesson.name}.html").read_text()
        if lesson.executed:
            assert "Outputs on this page: the <strong>fast</strong> fidelity" in page, lesson.name
        assert f'{lesson.name}.py' in page and "_downloads/" in page, f"{lesson.name}: no link to its source"
        assert "exercises.solution(" not in page, f"{lesson.name}: a key is asked for on the page"
    front = (root / "index.html").read_text()
    assert all(f"lessons/{lesson.name}.html" in front for lesson in site.lessons(ROOT))
    report = (root / "report.html").read_text()
    paper, beyond = report.index("The paper’s figures, table and claims"), report.index("Beyond the paper (")
    assert paper < beyond
    from stlreach_lite import report as report_rows

    rows = report_rows.rows(ROOT / "paper_figures")
    counts = re.findall(r"<h2>[^<]*\((\d+) rows\)", report)
    assert [int(c) for c in counts] == [sum(not report_rows.beyond_the_paper(r) for r in rows),
                                        sum(report_rows.beyond_the_paper(r) for r in rows)]
    assert sum(map(int, counts)) == len(rows)


@pytest.mark.skipif(not (CHROMIUM and CHROMEDRIVER), reason="no Chromium and ChromeDriver on this machine (Debian: "
                    "apt-get install chromium chromium-driver; .ci/run installs them)")
def test_every_page_in_chromium(built):
    """Each page opened in headless Chromium: images, internal links, typeset math, console, requests."""
    index, build_seconds, _ = built
    root = index.parent.resolve()
    pages = site_pages(root)
    assert {"index.html", "report.html"} <= {p.name for p in pages}
    for old in CHECK.glob("*.png"):
        old.unlink()
    ids: dict[Path, set[str]] = {}

    def anchors(path: Path) -> set[str]:
        if path not in ids:
            ids[path] = set(re.findall(r"""\bid=["']([^"']+)["']""", path.read_text(errors="replace")))
        return ids[path]

    failures, timings = [], []
    start = time.perf_counter()
    with chromium_driver(script_timeout=PAGE_TIMEOUT, logs=True) as driver:
        for page in pages:
            name = str(page.relative_to(root))
            opened = time.perf_counter()
            driver.get(page.as_uri() + (f"?q={SEARCHED}" if name == "search.html" else ""))
            state = driver.execute_async_script(PAGE_STATE)
            if name == "search.html" and not poll(lambda: driver.execute_script(SEARCH_RESULTS), 15, 0.5):
                failures.append(f"search.html: no page found for {SEARCHED!r}")
            if "error" in state:
                failures.append(f"{name}: {state['error']}")
                continue
            if not all(img["ok"] for img in state["images"]):  # give late images a moment, then judge
                poll(lambda: all(driver.execute_script("return Array.from(document.images).map("
                                                       "i => i.complete && i.naturalWidth > 0)")), 5, 0.5)
                state = driver.execute_async_script(PAGE_STATE)
            failures += [f"{name}: broken image {img['src']}" for img in state["images"] if not img["ok"]]
            for href in state["links"]:
                parts = urlsplit(href)
                if parts.scheme != "file":
                    continue
                target = Path(unquote(parts.path))
                if not target.is_relative_to(root):
                    failures.append(f"{name}: link out of the site {href}")
                elif not target.exists():
                    failures.append(f"{name}: broken link {href}")
                elif parts.fragment and target.suffix == ".html" and unquote(parts.fragment) not in anchors(target):
                    failures.append(f"{name}: link to a missing anchor {href}")
            if state["mathjax"] or state["math_sources"]:
                if not state["typeset"]:
                    failures.append(f"{name}: math on the page but nothing typeset by MathJax")
                failures += [f"{name}: MathJax error {text!r}" for text in state["math_errors"]]
            failures += [f"{name}: a slider note with no figure before it" for ok in state["notes"] if not ok]
            for entry in driver.get_log("browser"):
                if entry["level"] == "SEVERE":
                    failures.append(f"{name}: console error {entry['message'][:300]}")
            for entry in driver.get_log("performance"):
                message = json.loads(entry["message"])["message"]
                if message["method"] != "Network.requestWillBeSent":
                    continue
                url = message["params"]["request"]["url"]
                parts = urlsplit(url)
                inside = parts.scheme == "file" and Path(unquote(parts.path)).is_relative_to(root)
                if not inside and parts.scheme not in ("data", "blob", "about"):
                    failures.append(f"{name}: a request leaves the site: {url[:200]}")
            driver.save_screenshot(str(CHECK / (name.replace("/", "__").removesuffix(".html") + ".png")))
            timings.append(f"{time.perf_counter() - opened:5.1f} s  {name}: {len(state['images'])} images, "
                           f"{state['typeset']} formulas, {len(state['notes'])} slider notes")
    browse_seconds = time.perf_counter() - start
    (CHECK / "timings.txt").write_text(
        f"site build {build_seconds:.1f} s, {len(pages)} pages in Chromium {browse_seconds:.1f} s\n"
        + "\n".join(timings) + "\n")
    assert not failures, f"{len(failures)} problems on the site's pages:\n" + "\n".join(failures[:40])


def test_every_widget_shows_its_figure_at_its_default(built):
    """A lesson whose executed notebook shows a widget gets, in its place, the widget's figure and the
    note that it moves in JupyterLab, once per widget."""
    index, _, _ = built
    for lesson in site.lessons(ROOT, FIDELITIES):
        if lesson.executed is None:
            continue
        nb = json.loads(lesson.executed.read_text())
        views = site.slider_views(nb)
        page = (index.parent / "lessons" / f"{lesson.name}.html").read_text()
        assert page.count('class="course-note slider-note"') == views, lesson.name
        assert "widget-view+json" not in page and "jupyter-widgets" not in page, lesson.name


def test_each_paper_figure_is_saved_by_a_lesson():
    """The front page shows each of the paper's figures from paper_figures/ and names the lesson that saves it."""
    for figure in site.PAPER_FIGURES:
        for _, image in figure.panels:
            assert (ROOT / "paper_figures" / f"{image}.png").exists(), image
            assert site.figure_lesson(image, ROOT), f"no lesson saves {image} (the front page shows it)"


def test_a_slider_becomes_its_figure_and_a_note_and_a_progress_bar_goes():
    """lesson_notebook on a notebook of two widgets: a slider view (its Output area holds a PNG) and a
    tqdm progress bar; the page's notebook keeps the PNG, adds the note naming the slider's default,
    drops the bar and the widget state, and names the fidelity and the source under the title."""
    models = {
        "box": {"model_name": "VBoxModel", "state": {"children": ["IPY_MODEL_slider", "IPY_MODEL_out"]}},
        "slider": {"model_name": "FloatSliderModel", "state": {"description": "T [s]", "value": 7.0}},
        "out": {"model_name": "OutputModel", "state": {"outputs": [
            {"output_type": "display_data", "metadata": {}, "data": {"image/png": "iVBORw0KGgo="}}]}},
        "bar": {"model_name": "HBoxModel", "state": {"children": ["IPY_MODEL_progress"]}},
        "progress": {"model_name": "FloatProgressModel", "state": {"value": 3.0}},
    }

    def view(model_id):
        return {"output_type": "display_data", "metadata": {},
                "data": {site.WIDGET_VIEW: {"model_id": model_id}, "text/plain": "interactive(...)"}}

    nb = {"cells": [{"cell_type": "markdown", "metadata": {}, "source": "# 99 · A lesson\n\nIntro."},
                    {"cell_type": "code", "metadata": {}, "source": "view", "outputs": [view("bar"), view("box")]}],
          "metadata": {"widgets": {site.WIDGET_STATE: {"state": models}}}, "nbformat": 4, "nbformat_minor": 5}
    lesson = site.Lesson("99_lesson", "99 · A lesson", "", "", Path("x.ipynb"), "fast")
    page = site.lesson_notebook(nb, lesson, "src/99_lesson.py")
    assert site.slider_views(nb) == 1 and "widgets" not in page["metadata"]
    outputs = page["cells"][1]["outputs"]
    assert [list(o["data"])[0] for o in outputs] == ["image/png", "text/html"]
    assert "default values (T [s] = 7)" in outputs[1]["data"]["text/html"]
    title, banner = page["cells"][0]["source"].split("\n\n")[:2]
    assert title == "# 99 · A lesson" and "**fast** fidelity" in banner and "<src/99_lesson.py>" in banner


def test_the_report_splits_by_item():
    from stlreach_lite.report import beyond_the_paper

    def row(item, notebook):
        return {"item": item, "notebook": notebook}

    assert not beyond_the_paper(row("Fig. 1 centre", "05_hj_solving"))
    assert not beyond_the_paper(row("Monte Carlo", "08_mpc_runtime_assurance"))  # a lesson's check of a claim
    assert not beyond_the_paper(row("Fig. 1 centre, convergence", "bench_convergence"))
    assert beyond_the_paper(row("Sec. 3.2.1, beyond the paper", "bench_extensions"))
    assert beyond_the_paper(row("Beyond the paper", "09_runtime_monitor"))
    assert beyond_the_paper(row("stlpy benchmarks as scenarios", "bench_stlpy"))


def test_a_lesson_page_prefers_the_paper_fidelity(tmp_path):
    """Where make reproduce left a lesson's executed notebook, its page is built from it; else from make test's."""
    (tmp_path / "notebooks").mkdir()
    for name in ("01_one", "02_two"):
        (tmp_path / "notebooks" / f"{name}.py").write_text(f"# %% [markdown]\n# # {name[:2]} · {name[3:]}\n")
        site.save_executed({"cells": []}, name, "fast", tmp_path)
    site.save_executed({"cells": []}, "02_two", "paper", tmp_path)
    (tmp_path / "README.md").write_text("| 02 | `02_two`: the second | Sec. 1 | `x` | about 10 s |\n")
    one, two = site.lessons(tmp_path)
    assert (one.fidelity, two.fidelity) == ("fast", "paper") and two.executed.parent.name == "paper"
    assert one.stale and two.stale  # their executed notebooks hold no cells, the sources one each
    cells = [{"cell_type": "markdown", "metadata": {}, "source": "# 01 · one"}]
    site.save_executed({"cells": cells}, "01_one", "fast", tmp_path)
    assert not site.lessons(tmp_path)[0].stale
    assert (one.title, two.title, two.teaches, two.takes) == ("01 · one", "02 · two", "the second", "about 10 s")
    assert site.lessons(tmp_path, ("fast",))[1].fidelity == "fast"
    site.forget_executed("01_one", "fast", tmp_path)
    assert site.lessons(tmp_path)[0].executed is None
