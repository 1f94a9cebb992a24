"""The course as a static website: ``python -m stlreach_lite site`` (``make site``) writes
``build/site/index.html``, built offline with Sphinx and myst-nb from the lessons' executed notebooks.

Where the outputs come from: every run that executes a lesson keeps its executed notebook in
``build/executed/<fidelity>/NN_topic.ipynb`` (``make reproduce`` at the paper fidelity, ``make test``
at the fast one, through :func:`save_executed`). A lesson's page shows the paper fidelity's outputs
where that run left them, else the fast fidelity's, and says which. The front page's figures and the
report page are the committed ``paper_figures/`` (what ``make reproduce`` writes).

What the pages add to a notebook (:func:`lesson_notebook`): a line naming the fidelity of its outputs
(and saying so where the lesson's source has changed since they were made) with a link to download its
``.py`` source, and under each slider a note that it moves in JupyterLab: a widget's view is replaced
by what it showed at its default values (the outputs and pictures kept in the notebook's widget
state), since a static page runs no kernel; a progress bar's widget is dropped.

The report page splits ``REPORT.md``'s rows with :func:`stlreach_lite.report.beyond_the_paper`: the
paper's figures, Table 1 and claims first (figures by number, then the table, then the claims, each in
lesson order), then what the paper does not measure.

Nothing on a page loads from outside the site: MathJax is bundled (sphinx-mathjax-offline), the
theme's fonts and scripts ship in it, and the widget manager (which a CDN would serve) is left out.

This module imports neither Sphinx nor nbformat at import time: the test run's conftest calls
:func:`save_executed` for every notebook it executes.
"""

from __future__ import annotations

import json
import re
import shutil
import warnings
from dataclasses import dataclass
from pathlib import Path

from .meta import project_root

#: (fidelity) -> the folder of that fidelity's executed notebooks, under the repository's build/
EXECUTED = Path("build") / "executed"
SITE = Path("build") / "site"
#: the order a lesson page prefers its outputs in
PREFERRED_FIDELITIES = ("paper", "fast")


def executed_dir(fidelity: str, root: Path | None = None) -> Path:
    return (root or project_root()) / EXECUTED / fidelity


def save_executed(nb, name: str, fidelity: str, root: Path | None = None) -> Path:
    """Write an executed notebook (an ``nbformat`` node or its dict) as ``build/executed/<fidelity>/<name>.ipynb``."""
    folder = executed_dir(fidelity, root)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.ipynb"
    tmp = path.with_suffix(".ipynb.tmp")
    tmp.write_text(json.dumps(nb, indent=1, ensure_ascii=False) + "\n")
    tmp.replace(path)
    return path


def forget_executed(name: str, fidelity: str, root: Path | None = None) -> None:
    """Remove a lesson's executed notebook of ``fidelity`` (its run failed: its old outputs are stale)."""
    (executed_dir(fidelity, root) / f"{name}.ipynb").unlink(missing_ok=True)


# ---------------------------------------------------------------- the lessons


@dataclass(frozen=True)
class Lesson:
    """One lesson: its notebook's name (``03_conflict_example``), title, what it teaches and how long
    it takes (the README's lesson table), and the executed notebook its page is built from (``None``
    where no run left one: the page then shows the source without outputs)."""

    name: str
    title: str
    teaches: str
    takes: str
    executed: Path | None
    fidelity: str | None
    #: whether the lesson's source has changed since its executed notebook was made (its cells differ)
    stale: bool = False

    @property
    def number(self) -> str:
        return self.name[:2]


def readme_lessons(root: Path | None = None) -> dict[str, tuple[str, str]]:
    """The README's lesson table: ``{"03": (what it teaches, how long it takes at the fast fidelity)}``."""
    found = {}
    readme = (root or project_root()) / "README.md"
    for line in readme.read_text().splitlines() if readme.exists() else []:
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if len(cells) == 5 and re.fullmatch(r"\d\d", cells[0]):
            teaches = cells[1].split(":", 1)[1].strip() if ":" in cells[1] else cells[1]
            found[cells[0]] = (teaches, cells[4])
    return found


def _title(source: Path) -> str:
    match = re.search(r"^# # (.+)$", source.read_text(), flags=re.MULTILINE)
    return match.group(1).strip() if match else source.stem


def _cells(nb: dict) -> list[tuple[str, str]]:
    def text(source):
        return "".join(source) if isinstance(source, list) else source

    return [(cell["cell_type"], text(cell["source"])) for cell in nb.get("cells", [])]


def same_cells(executed: Path, source: Path) -> bool:
    """Whether an executed notebook was made from the lesson's source as it is now: the same cells."""
    import jupytext

    return _cells(json.loads(executed.read_text())) == _cells(jupytext.read(source))


def lessons(root: Path | None = None, fidelities: tuple[str, ...] = PREFERRED_FIDELITIES) -> list[Lesson]:
    """Every lesson in reading order, each with the executed notebook its page shows: the first of
    ``fidelities`` (paper before fast) that a run left, and whether the source changed since."""
    root = root or project_root()
    table = readme_lessons(root)
    found = []
    for source in sorted((root / "notebooks").glob("[0-9][0-9]_*.py")):
        executed, fid = None, None
        for candidate in fidelities:
            path = executed_dir(candidate, root) / f"{source.stem}.ipynb"
            if path.exists():
                executed, fid = path, candidate
                break
        teaches, takes = table.get(source.stem[:2], ("", ""))
        stale = executed is not None and not same_cells(executed, source)
        found.append(Lesson(source.stem, _title(source), teaches, takes, executed, fid, stale))
    return found


# ---------------------------------------------------------------- what a page adds to a notebook

WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
WIDGET_STATE = "application/vnd.jupyter.widget-state+json"
SLIDER_NOTE = ("Its sliders move in JupyterLab (open the lesson there); this page shows its figure at their "
               "default values{values}.")
FIDELITY_WORDS = {
    "paper": "the **paper** fidelity (executed by `make reproduce`)",
    "fast": "the **fast** fidelity (executed by `make test`; `make reproduce` runs the paper's)",
}


def _widget_models(nb: dict) -> dict:
    return nb.get("metadata", {}).get("widgets", {}).get(WIDGET_STATE, {}).get("state", {})


#: a widget model a reader moves or presses (a slider, a menu, a button): a widget with one is a slider view
CONTROL_MODEL = re.compile(r"(Slider|Dropdown|ToggleButtons?|Checkbox|RadioButtons|Select\w*|Button|Play|Text)Model$")
PROGRESS_MODEL = re.compile(r"(Float|Int)ProgressModel$")


@dataclass
class WidgetView:
    """What a widget showed when its notebook ran, from its stored state: the outputs of its ``Output``
    areas and its ``Image`` pictures in the order of its children, ``"label = value"`` for each of its
    controls, and whether it is a progress bar (tqdm's, in a notebook)."""

    outputs: list
    controls: list
    progress: bool


def widget_default_view(models: dict, model_id: str) -> WidgetView:
    view, seen = WidgetView([], [], False), set()

    def visit(mid: str) -> None:
        model = models.get(mid)
        if model is None or mid in seen:
            return
        seen.add(mid)
        state, name = model.get("state", {}), model.get("model_name", "")
        if name == "OutputModel":
            view.outputs.extend(state.get("outputs", []))
        elif name == "ImageModel":
            picture = next((b["data"] for b in model.get("buffers", []) if b.get("path") == ["value"]), None)
            if picture:
                kind = state.get("format", "png")
                view.outputs.append({"output_type": "display_data", "metadata": {},
                                     "data": {f"image/{kind}": picture, "text/plain": "<picture>"}})
        elif PROGRESS_MODEL.search(name):
            view.progress = True
        elif CONTROL_MODEL.search(name):
            value = state.get("value")
            shown = f"{value:g}" if isinstance(value, float) else str(value)
            label = state.get("description", "")
            view.controls.append(f"{label} = {shown}" if label and "value" in state else label or name)
        for child in state.get("children", []):
            visit(str(child).removeprefix("IPY_MODEL_"))

    visit(model_id)
    return view


def slider_views(nb: dict) -> int:
    """How many outputs of an executed notebook are widgets a reader moves (a slider view, not a progress bar)."""
    models = _widget_models(nb)
    return sum(bool(widget_default_view(models, output["data"][WIDGET_VIEW].get("model_id", "")).controls)
               for cell in nb.get("cells", []) for output in cell.get("outputs", [])
               if WIDGET_VIEW in output.get("data", {}))


def _note(text: str) -> dict:
    return {"output_type": "display_data", "metadata": {},
            "data": {"text/html": f'<p class="course-note slider-note">{text}</p>', "text/plain": text}}


def lesson_notebook(nb: dict, lesson: Lesson, source_link: str) -> dict:
    """The notebook a lesson page is built from: a line under its title naming the fidelity of its
    outputs and linking its source, each widget replaced by its figure at the default values and a
    note that it moves in JupyterLab, and no widget state left (the page runs no widget manager)."""
    nb = json.loads(json.dumps(nb))  # a copy
    models = _widget_models(nb)
    for cell in nb.get("cells", []):
        if cell.get("cell_type") != "code":
            continue
        outputs = []
        for output in cell.get("outputs", []):
            view = output.get("data", {}).get(WIDGET_VIEW)
            if view is None:
                outputs.append(output)
                continue
            shown = widget_default_view(models, view.get("model_id", ""))
            if shown.progress and not shown.controls:  # a progress bar: nothing to see once it has run
                continue
            outputs += shown.outputs
            if shown.controls:
                values = [c for c in shown.controls if " = " in c]
                outputs.append(_note(SLIDER_NOTE.format(values=f" ({', '.join(values)})" if values else "")))
        cell["outputs"] = outputs
    nb.get("metadata", {}).pop("widgets", None)
    where = (f"Outputs on this page: {FIDELITY_WORDS.get(lesson.fidelity, lesson.fidelity)}."
             if lesson.fidelity else "No executed outputs yet: run `make test` or `make reproduce`, then `make site`.")
    if lesson.stale:
        where += (" **The lesson's source has changed since they were made**: the text is the run's; run it again "
                  "for outputs of the text as it is now.")
    line = (f"{where} Source: {{download}}`{lesson.name}.py <{source_link}>` (jupytext percent format; "
            f"`.venv/bin/jupyter lab notebooks/{lesson.name}.py` opens it as a notebook).")
    banner = f"```{{container}} course-note fidelity-note\n{line}\n```"
    cells = nb.get("cells", [])
    first = next((c for c in cells if c.get("cell_type") == "markdown"), None)
    if first is None:
        cells.insert(0, {"cell_type": "markdown", "metadata": {}, "source": f"# {lesson.title}\n\n{banner}"})
        return nb
    text = "".join(first["source"]) if isinstance(first["source"], list) else first["source"]
    title, _, rest = text.partition("\n") if text.startswith("# ") else ("", "", text)
    first["source"] = "\n\n".join(part for part in (title, banner, rest.strip("\n")) if part)
    return nb


# ---------------------------------------------------------------- the front page and the report page


@dataclass(frozen=True)
class PaperFigure:
    """One of the paper's figures: its label, its caption (quoted from the paper), and its panels as
    ``(panel, figure file in paper_figures/)``; :func:`figure_lesson` finds the lesson that saves each."""

    label: str
    caption: str
    panels: tuple[tuple[str, str], ...]


PAPER_FIGURES = (
    PaperFigure("Fig. 1", "Simulation environment and results of Scenario 1. (*Left*) Scenario 1 map. (*Center*) "
                "Simulation result with $T=8 [s]$. (*Right*) Runtime assurance of MPC under unexpected environment "
                "changes with $T=10[s]$",
                (("Left", "fig1_left_map"), ("Center", "fig1_center_brt"),
                 ("Center, the Monte Carlo", "fig1_center_monte_carlo"), ("Right", "fig1_right_runtime_assurance"))),
    PaperFigure("Fig. 2", "Simulation environment and results of Scenario 2. (*Left*) Scenario 2 map. (*Center*) "
                "Simulation result with $T=10[s]$. (*Right*) Simulation result with $T=11[s]$.",
                (("Left", "fig2_left_map"), ("Center and right", "fig2_center_right_brt"))),
    PaperFigure("Fig. 3", "Simulation environment and results of Scenario 3. (*Left*) Scenario 3 map. (*Right*) "
                "Simulation result with $T=20s$.",
                (("Left", "fig3_left_map"), ("Right", "fig3_right_brt"))),
    PaperFigure("Section 3.2.1's figure", "Example of conflict", (("", "03_conflict_example"),)),
    PaperFigure("Appendix figure", "(*Left*) Scenario 1, $T=9[s]$ (*Right*) Scenario 2, $T=10[s]$",
                (("Left and right", "appendix_brt_hj_vs_network"),)),
)


def figure_lesson(image: str, root: Path | None = None) -> str | None:
    """The lesson whose source saves ``paper_figures/<image>.png`` (names it in quotes and calls
    ``report.save_figure``), or ``None``."""
    for source in sorted(((root or project_root()) / "notebooks").glob("[0-9][0-9]_*.py")):
        text = source.read_text()
        if f'"{image}"' in text and "save_figure(" in text:
            return source.stem
    return None


#: the paper's Table 1, "Computation time ([s])": (row, report item) in the paper's order
TABLE_1 = (("Baseline", "Table 1, Baseline"), ("Proposed", "Table 1, Proposed"))


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ").replace("$", "\\$")


def _table(header: list[str], body: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in body]
    return "\n".join(lines)


def _lesson_link(name: str, titles: dict[str, str]) -> str:
    return f"[{titles.get(name, name)}](lessons/{name}.ipynb)"


def front_page(found: list[Lesson], report_rows: list[dict], figures_fidelity: str, root: Path | None = None) -> str:
    """``index.md``: the sequence of lessons, the paper's figures beside their captions, Table 1."""
    titles = {lesson.name: lesson.title for lesson in found}
    counts = {fid: sum(lesson.fidelity == fid for lesson in found) for fid in (*PREFERRED_FIDELITIES, None)}
    outputs = "; ".join(f"{n} at the {fid} fidelity" if fid else f"{n} not run yet" for fid, n in counts.items() if n)
    sequence = _table(
        ["#", "lesson", "what it teaches", "takes (fast, 2 cores)", "outputs here"],
        [[lesson.number, f"[{lesson.title}](lessons/{lesson.name}.ipynb)", lesson.teaches, lesson.takes,
          lesson.fidelity or "not run"] for lesson in found],
    )
    parts = [
        "# stlreach-lite: a course on DeepSTLReach",
        "",
        "The runnable companion to *Signal Temporal Logic Verification and Synthesis Using Deep Reachability "
        "Analysis and Layered Control Architecture* (DeepSTLReach, Choi et al., arXiv:2602.23313): STL "
        "robustness, backward reachable tubes on hj-reachability, a penalised value network, MILP planning and "
        "MPC with barriers, one lesson each. Read the lessons here; run them in JupyterLab "
        "(`.venv/bin/jupyter lab notebooks/`), where the exercises check your answers and the sliders move.",
        "",
        f"```{{container}} course-note fidelity-note\nThe lessons' outputs on this site: {outputs} (each lesson's "
        f"page says which). The figures and the table below are the committed `paper_figures/`, at the "
        f"{figures_fidelity} fidelity (`make reproduce` writes them); so is the [report](report.md).\n```",
        "",
        "## The lessons, in reading order",
        "",
        sequence,
        "",
        "## The paper's figures",
        "",
        "Each caption is quoted from the paper; beside it, our reproduction and the lesson that makes it.",
        "",
    ]
    for figure in PAPER_FIGURES:
        parts += [f"### {figure.label}", "", "```{list-table}", ":widths: 60 40", ""]
        for index, (panel, image) in enumerate(figure.panels):
            lesson = figure_lesson(image, root)
            made_by = f"made by lesson {_lesson_link(lesson, titles)}" if lesson else "no lesson saves it now"
            caption = f"The paper's caption: \u201c{figure.caption}\u201d\n\n    " if index == 0 else ""
            where = f"**{panel}**: " if panel else ""
            parts += [f"* - ![{figure.label} {panel}](figures/{image}.png)",
                      f"  - {caption}{where}`{image}.png`, {made_by}", ""]
        parts += ["```", ""]
    by_item = {}
    for row in report_rows:
        by_item.setdefault(row["item"], []).append(row)
    table = [[name, row["quantity"], row["paper"], row["ours"], row["note"]]
             for name, item in TABLE_1 for row in by_item.get(item, [])]
    parts += ["## Table 1", "", "> Computation time ([s])", ">", "> (the paper's caption)", "",
              _table(["", "quantity", "paper", "ours", "note"], table), "",
              f"Made by lesson {_lesson_link('06_penalized_network', titles)}. Every reproduced figure and number, "
              "with the paper's value beside ours: [the reproduction report](report.md).", "",
              "```{toctree}", ":hidden:", ":maxdepth: 1", "",
              *[f"lessons/{lesson.name}" for lesson in found], "report", "```", ""]
    return "\n".join(parts)


_FIGURE_NUMBER = re.compile(r"Fig\.\s*(\d+)|Appendix", re.IGNORECASE)


def _paper_order(row: dict, notebooks: list[str]) -> tuple:
    """Figures (by number, the appendix's last), then Table 1, then the claims, each in lesson order."""
    item = row["item"]
    figure = _FIGURE_NUMBER.search(item)
    kind = 0 if figure else 1 if item.startswith("Table") else 2
    number = int(figure.group(1)) if figure and figure.group(1) else 99
    place = notebooks.index(row["notebook"]) if row["notebook"] in notebooks else len(notebooks)
    return kind, number if kind == 0 else 0, place


def report_page(report_rows: list[dict], lesson_names: set[str] = frozenset()) -> str:
    """``report.md``: REPORT.md's rows in two parts, the paper's figures, table and claims first, then
    the measurements beyond the paper (:func:`stlreach_lite.report.beyond_the_paper`)."""
    from .report import beyond_the_paper

    notebooks = [row["notebook"] for row in report_rows]
    notebooks = sorted(dict.fromkeys(notebooks), key=lambda n: (n.startswith("bench_"), n))
    paper = sorted((r for r in report_rows if not beyond_the_paper(r)), key=lambda r: _paper_order(r, notebooks))
    beyond = [r for r in report_rows if beyond_the_paper(r)]
    beyond.sort(key=lambda r: notebooks.index(r["notebook"]))
    header = ["item", "quantity", "paper", "ours", "fidelity", "made by", "note"]
    made_at = [row["fidelity"] for row in report_rows]
    fidelities = ", ".join(f"{made_at.count(fid)} rows at the {fid} fidelity" for fid in sorted(set(made_at)))

    def made_by(notebook):  # a lesson's page, or the benchmark's (or a lesson's that is no more) name
        return f"[{notebook}](lessons/{notebook}.ipynb)" if notebook in lesson_names else notebook

    def body(rows):
        return [[r["item"], r["quantity"], r["paper"], r["ours"], r["fidelity"], made_by(r["notebook"]), r["note"]]
                for r in rows]

    return "\n".join([
        "# Reproduction report",
        "",
        "```{container} course-note fidelity-note\nThe rows of the committed `paper_figures/REPORT.md` (`make "
        "reproduce` writes the lessons' rows, each benchmark in `benchmarks/` its own): the paper's value, ours, "
        f"the fidelity it was made at ({fidelities}), what made it, and why they differ where they do.\n```",
        "",
        f"## The paper's figures, table and claims ({len(paper)} rows)",
        "",
        "::::{container} report-table", _table(header, body(paper)), "::::",
        "",
        f"## Beyond the paper ({len(beyond)} rows)",
        "",
        "Measurements the paper does not make: the benchmarks of the engine, the network conditioned on where "
        "the obstacle is, and the runtime monitor.",
        "",
        "::::{container} report-table", _table(header, body(beyond)), "::::",
        "",
    ])


# ---------------------------------------------------------------- Sphinx

CONF = '''\
# Written by stlreach_lite.site for each build (edit that module, not this file).
project = "stlreach-lite"
html_title = "stlreach-lite: a course on DeepSTLReach"
extensions = ["myst_nb", "sphinx-mathjax-offline"]
exclude_patterns = ["_build", "**.ipynb_checkpoints"]
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence"]
myst_heading_anchors = 3
nb_execution_mode = "off"        # the outputs are the executed notebooks'; nothing runs here
nb_ipywidgets_js = {}            # no widget manager (a CDN would serve it): widgets are drawn as figures
nb_output_stderr = "remove"      # progress bars; a warning fails the test run before it gets here
nb_merge_streams = True
html_theme = "sphinx_book_theme"
html_context = {"default_mode": "light"}  # the theme's script logs an error when no mode is given
html_theme_options = {"use_download_button": False, "use_fullscreen_button": False,
                      "show_toc_level": 2, "navigation_with_keys": False}
html_static_path = ["_static"]
html_css_files = ["course.css"]
html_use_index = False
html_show_search_summary = False  # a summary fetches each page found, which a page opened from the disk may not
html_copy_source = False
html_show_sourcelink = False
html_last_updated_fmt = "%Y-%m-%d %H:%M"
suppress_warnings = ["myst.header"]  # a lesson's sections start at ## under its # title
'''

CSS = '''\
.course-note { border-left: 4px solid #2a6fb0; background: #eef4fb; padding: 0.4em 0.8em; margin: 0.6em 0; }
.slider-note { font-style: italic; }
table.docutils td, table.docutils th { vertical-align: top; }
/* the report's seven columns: the page's full width, a smaller type */
.bd-content:has(.report-table) .bd-article-container { max-width: none !important; }
.bd-content:has(.report-table) .bd-sidebar-secondary { display: none; }
.report-table table { font-size: 0.78em; }
.report-table td, .report-table th { padding: 0.25em 0.45em; }
'''


def write_sources(target: Path, found: list[Lesson], root: Path) -> None:
    """The Sphinx project: conf.py, the front page, the report page, each lesson's notebook and source."""
    import jupytext

    from .report import rows

    if target.exists():
        shutil.rmtree(target)
    (target / "_static").mkdir(parents=True)
    (target / "lessons" / "src").mkdir(parents=True)
    (target / "figures").mkdir()
    (target / "conf.py").write_text(CONF)
    (target / "_static" / "course.css").write_text(CSS)
    figures = root / "paper_figures"
    report_rows = rows(figures)
    lesson_rows = [row for row in report_rows if not row["notebook"].startswith("bench_")]
    figures_fidelity = " and ".join(sorted({row["fidelity"] for row in lesson_rows})) or "paper"
    for figure in PAPER_FIGURES:
        for _, image in figure.panels:
            shutil.copy2(figures / f"{image}.png", target / "figures" / f"{image}.png")
    (target / "index.md").write_text(front_page(found, report_rows, figures_fidelity, root))
    (target / "report.md").write_text(report_page(report_rows, {lesson.name for lesson in found}))
    for lesson in found:
        source = root / "notebooks" / f"{lesson.name}.py"
        shutil.copy2(source, target / "lessons" / "src" / source.name)
        nb = json.loads(lesson.executed.read_text()) if lesson.executed else json.loads(jupytext.writes(
            jupytext.read(source), fmt="ipynb"))  # a stale notebook keeps its own cells: its outputs are theirs
        page = lesson_notebook(nb, lesson, f"src/{source.name}")
        (target / "lessons" / f"{lesson.name}.ipynb").write_text(json.dumps(page, indent=1, ensure_ascii=False))


def build(out: Path | None = None, root: Path | None = None, quiet: bool = True,
          fidelities: tuple[str, ...] = PREFERRED_FIDELITIES) -> Path:
    """Build the website into ``out`` (default ``build/site/``) from the executed notebooks of the first
    of ``fidelities`` each lesson has, and return its ``index.html``. Sphinx's warnings are errors (a
    broken reference or image fails the build)."""
    from sphinx.cmd.build import build_main

    root = root or project_root()
    out = out or root / SITE
    found = lessons(root, fidelities)
    if not any(lesson.executed for lesson in found):
        raise FileNotFoundError(f"no executed lessons in {root / EXECUTED}: run `make test` (fast) or "
                                "`make reproduce` (paper) first, then `make site`")
    work = out.parent / f"{out.name}-work"  # Sphinx's sources, doctrees, images and pages, then moved to out
    write_sources(work / "src", found, root)
    html = work / "html"
    for stale in (html, work / "doctrees", work / "jupyter_execute"):
        shutil.rmtree(stale, ignore_errors=True)
    args = ["-b", "html", "-W", "--keep-going", "-E", "-d", str(work / "doctrees"),
            *(["-q"] if quiet else []), str(work / "src"), str(html)]
    with warnings.catch_warnings():  # the theme and myst-parser use APIs Sphinx 11 removes: not ours to fix
        warnings.filterwarnings("ignore", category=DeprecationWarning, module=r"(sphinx_book_theme|myst_\w+)")
        warnings.filterwarnings("ignore", message=r".*is deprecated. Check CHANGES for Sphinx API")
        failed = build_main(args) != 0
    if failed:
        raise RuntimeError(f"Sphinx failed to build {out} from {work / 'src'} (its warnings are above)")
    shutil.rmtree(out, ignore_errors=True)
    html.replace(out)
    return out / "index.html"


def main() -> int:
    import time

    start = time.perf_counter()
    try:
        index = build()
    except (FileNotFoundError, RuntimeError) as error:
        print(error)
        return 1
    for lesson in lessons():
        print(f"  {lesson.name}: {lesson.fidelity or 'no outputs yet'}"
              + (" (its source has changed since: run it again)" if lesson.stale else ""))
    size = sum(f.stat().st_size for f in index.parent.rglob("*") if f.is_file())
    print(f"built {index} ({size / 2**20:.1f} MiB) in {time.perf_counter() - start:.0f} s; open it in a browser")
    return 0
