"""Sliders that redraw a figure, built so that a broken callback fails loudly.

ipywidgets catches exceptions raised inside a callback and prints them into the output area, so
under ``pytest --nbmake`` a broken slider would pass. :func:`live` therefore calls the plotting
function once directly, with the sliders' initial values, before it wires them up.
"""

from __future__ import annotations

from collections.abc import Callable

import matplotlib.pyplot as plt


def live(plot: Callable[..., object], **controls):
    """``live(draw, x=FloatSlider(...), ...)``: call ``draw(x=...)`` once, then return the widget.

    ``plot`` draws a new figure from keyword arguments named like the controls. The direct call
    raises any error in it; what it displays is captured and its figures closed, so that only
    the interactive copy is shown.
    """
    import ipywidgets
    from IPython.utils.capture import capture_output

    initial = {name: control.value for name, control in controls.items()}
    before = set(plt.get_fignums())
    with capture_output():
        result = plot(**initial)
    for number in set(plt.get_fignums()) - before:
        plt.close(number)
    widget = ipywidgets.interactive(plot, **controls)
    widget.first_result = result
    return widget


def show_png(fig, dpi: float | None = None) -> None:
    """Display ``fig`` as one PNG and close it: for a slider's redraw, instead of ``plt.show()``.

    The notebook's inline backend saves a figure with ``bbox_inches="tight"``, which draws it twice
    (once to measure, once to render), about half of a three-panel map's redraw time; a figure laid
    out by hand (``fig.subplots_adjust``) needs neither."""
    import io

    from IPython.display import Image, display

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi or fig.dpi)
    plt.close(fig)
    display(Image(data=buffer.getvalue(), format="png"))


def live_with_status(plot: Callable[..., object], **controls):
    """:func:`live` for a redraw that takes seconds: under the controls a line says "computing..." from
    the moment a control changes until the new figure is drawn, then how long that took; the old
    figure stays until the new one replaces it. ``plot`` is called once directly with the initial
    values (so an error in it raises), and what that call displayed is the widget's first picture:
    the cell runs it once, not twice. Returns the box of controls, status line and output."""
    import time

    import ipywidgets
    from IPython.utils.capture import capture_output

    initial = {name: control.value for name, control in controls.items()}
    with capture_output() as shown:
        result = plot(**initial)
    status, out = ipywidgets.Label(value=""), ipywidgets.Output()
    with out:
        shown.show()

    def redraw(_change=None):
        status.value = "computing..."
        start = time.perf_counter()
        with out:
            out.clear_output(wait=True)
            plot(**{name: control.value for name, control in controls.items()})
            plt.show()
        status.value = f"redrawn in {time.perf_counter() - start:.1f} s"

    for control in controls.values():
        control.observe(redraw, "value")
    box = ipywidgets.VBox([*controls.values(), status, out])
    box.first_result = result
    return box


class MovingRegionView:
    """Two sliders drag a region (``family.moving``) while a family's learned feasible set
    ``{h_theta(t, x, c) < 0}`` (light) and its certified part ``{h_theta < -delta}`` (dark) redraw on the
    ``(p_x, p_y)`` plane at rest: the network on ``points^2`` states (by default finer than the
    family's HJ grid), each cell's pixels taken from one of three copies of a picture drawn once (the
    map with its axes, its legend and its region names, plain, tinted learned and tinted certified,
    the names drawn over the tint so that they stay legible) and sent as a PNG: no matplotlib in the
    loop, so that a move redraws at once. The button solves the HJ tube for the current offset
    (:class:`~stlreach_lite.families.TubeFamily`: one HJ solve unless it is cached, with progress bars)
    and draws it below.

    ``frame(dx, dy)`` is what a slider move runs (call it directly to test it); ``seconds`` keeps how
    long each took, network and image included (the browser's drawing is not counted)."""

    COLORS = {"learned": (70, 130, 230), "certified": (20, 50, 150), "moving": (214, 39, 40)}
    ALPHAS = {"learned": 0.45, "certified": 0.7}  # a certified cell is tinted over the learned tint
    #: the picture's margins around the map, in pixels: axes and their labels left and below, the legend right
    MARGINS = {"left": 58, "bottom": 44, "top": 30, "right": 215}

    def __init__(self, sc, family, t: float = 0.0, points: int = 61, pixels: int = 6):
        import numpy as np

        self.sc, self.family, self.t, self.points, self.pixels = sc, family, float(t), points, pixels
        xmin, xmax, ymin, ymax = sc.position_bounds
        self.xs, self.ys = np.linspace(xmin, xmax, points), np.linspace(ymin, ymax, points)
        gx, gy = np.meshgrid(self.xs, self.ys[::-1])  # image rows from the top
        self.states = np.column_stack([gx.ravel(), gy.ravel(), np.zeros((gx.size, sc.state_dim - 2))])
        # the three copies of the picture (0 infeasible, 1 learned, 2 certified), and of their map part
        # per cell: axes class, cell row, pixel row in it, cell column, pixel column in it, rgb
        self._pictures = np.stack([self._picture(tint) for tint in (None, "learned", "certified")])
        size, m = points * pixels, self.MARGINS
        self._map_rows, self._map_cols = slice(m["top"], m["top"] + size), slice(m["left"], m["left"] + size)
        self._tinted = self._pictures[:, self._map_rows, self._map_cols].reshape(3, points, pixels, points, pixels, 3)
        self.seconds: list[float] = []
        self.truth = None  # the TubeFamily behind the button, made on first use

    def _picture(self, tint: str | None):
        """The map without the moving region, its axes (metres), the legend and the region names, with
        the whole map tinted ``tint`` (``learned``, or ``certified`` over ``learned``) under the names."""
        import numpy as np
        from matplotlib.patches import Patch, Rectangle

        from .plotting import ROLE_STYLE, draw_map

        size, m = self.points * self.pixels, self.MARGINS
        width, height = m["left"] + size + m["right"], m["bottom"] + size + m["top"]
        fig = plt.figure(figsize=(width / 100, height / 100), dpi=100)
        ax = fig.add_axes((m["left"] / width, m["bottom"] / height, size / width, size / height))
        shown = self.sc.without(self.family.moving)
        draw_map(shown, ax, labels=False)
        ax.set_aspect("auto")  # the axes fill their pixels exactly: each cell is pixels x pixels
        xmin, xmax, ymin, ymax = self.sc.position_bounds
        layers = {"learned": ["learned"], "certified": ["learned", "certified"], None: []}[tint]
        for layer in layers:
            ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, lw=0, zorder=5,
                                   color=np.array(self.COLORS[layer]) / 255, alpha=self.ALPHAS[layer]))
        for name, box in shown.regions.items():  # outlines and names over any tint, the names on a light box
            if shown.roles[name] == "road":
                continue
            x0, x1, y0, y1 = box.extent
            for lw, ec in ((3.0, "white"), (1.4, ROLE_STYLE[shown.roles[name]]["color"])):  # a colour on white
                ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, lw=lw, zorder=6, ec=ec))
            ax.annotate(name, box.center, ha="center", va="center", fontsize=9, zorder=7,
                        bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85})
        ax.set_xlabel("$p_x$ [m]")
        ax.set_ylabel("$p_y$ [m]")
        ax.tick_params(labelsize=8)
        ax.set_title(f"at rest, t = {self.t:g} s: the network's sets", fontsize=9)
        white = np.ones(3)
        learned = (1 - self.ALPHAS["learned"]) * white + self.ALPHAS["learned"] * np.array(self.COLORS["learned"]) / 255
        certified = (1 - self.ALPHAS["certified"]) * learned + self.ALPHAS["certified"] * np.array(
            self.COLORS["certified"]) / 255
        handles = [Patch(color=learned, label="learned feasible\n$h_\\theta < 0$"),
                   Patch(color=certified, label="certified feasible\n$h_\\theta < -\\delta(t)$"),
                   Patch(color=np.array(self.COLORS["moving"]) / 255, alpha=0.6,
                         label=f"{self.family.moving}, moved by the sliders"),
                   Patch(color="white", ec="0.5", label="infeasible")]
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.03, 1.0), borderaxespad=0, fontsize=8,
                  frameon=False)
        fig.canvas.draw()
        rgb = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
        plt.close(fig)
        return rgb[:height, :width]

    def _pixel_box(self, box):
        """The rows and columns of the picture that ``box`` covers on the map."""
        xmin, xmax, ymin, ymax = self.sc.position_bounds
        size, top, left = self.points * self.pixels, self.MARGINS["top"], self.MARGINS["left"]
        col = lambda x: int(round((x - xmin) / (xmax - xmin) * size))  # noqa: E731
        row = lambda y: int(round((ymax - y) / (ymax - ymin) * size))  # noqa: E731
        return (slice(top + max(0, row(box.hi[1])), top + min(size, row(box.lo[1]))),
                slice(left + max(0, col(box.lo[0])), left + min(size, col(box.hi[0]))))

    def frame(self, dx: float = 0.0, dy: float = 0.0) -> bytes:
        """The PNG for ``moving`` shifted by ``(dx, dy)``."""
        import io
        import time

        import numpy as np
        from PIL import Image

        start = time.perf_counter()
        value = self.family.value(self.states, self.t, (dx, dy)).reshape(self.points, self.points)
        cells = (value < 0).astype(np.intp) + (value < -self.family.margin_at(self.t))
        size = self.points * self.pixels
        which = cells[:, None, :, None, None]  # each cell's class, broadcast over its pixels
        tinted = self._tinted
        image = self._pictures[0].copy()  # the axes, the legend and the names: the same in every copy
        cell_pixels = np.where(which == 2, tinted[2], np.where(which == 1, tinted[1], tinted[0]))
        image[self._map_rows, self._map_cols] = cell_pixels.reshape(size, size, 3)
        rows, cols = self._pixel_box(self.sc.regions[self.family.moving].shifted((dx, dy)))
        image[rows, cols] = 0.4 * image[rows, cols] + 0.6 * np.array(self.COLORS["moving"], np.float32)
        buffer = io.BytesIO()
        Image.fromarray(image).save(buffer, format="png", compress_level=1)
        self.seconds.append(time.perf_counter() - start)
        return buffer.getvalue()

    def truth_cached(self, dx: float = 0.0, dy: float = 0.0) -> bool:
        """Whether the HJ tube behind :meth:`truth_figure` at this offset is in the cache (so the figure
        costs a second, not a solve)."""
        from . import cache, reach
        from .families import family_question

        moved, spec, options = family_question(self.sc, self.family.spec, self.family.moving, (dx, dy))
        return cache.contains_key("tubes", reach.tube_key(moved, spec, **options))

    def truth_figure(self, dx: float = 0.0, dy: float = 0.0):
        """The HJ tube's zero level for the current offset over the learned and certified sets."""
        from .families import TubeFamily
        from .plotting import draw_map, draw_zero_level
        from .tube import slice_of

        if self.truth is None:
            self.truth = TubeFamily(self.sc, self.family.spec, self.family.moving)
        tube = self.truth.tube((dx, dy))
        moved = self.sc.moved({self.family.moving: (dx, dy)})
        fig, ax = plt.subplots(figsize=(7.2, 5))
        draw_map(moved, ax)
        rest = {name: 0.0 for name in tube.state_names[2:]}
        learned = slice_of(lambda x, s: self.family.value(x, s, (dx, dy)), self.t, tube.state_names, self.xs,
                           self.ys, rest)
        draw_zero_level(ax, learned, label="learned $h_\\theta = 0$ (filled: feasible)", colors="tab:blue", fill=True)
        certified = type(learned)(learned.x, learned.y, learned.values + self.family.margin_at(self.t), learned.xlabel,
                                  learned.ylabel)
        draw_zero_level(ax, certified, label="certified $h_\\theta = -\\delta(t)$", colors="navy", linestyles="--")
        draw_zero_level(ax, tube.slice(self.t, **rest), label="HJ truth $h = 0$", colors="k")
        ax.set_xlabel("$p_x$ [m]")
        ax.set_ylabel("$p_y$ [m]")
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0, fontsize=8)  # beside: covers nothing
        ax.set_title(f"{self.family.moving} moved by ({dx:+.2f}, {dy:+.2f}) m, t = {self.t:g} s, at rest", fontsize=10)
        fig.tight_layout()
        return fig

    def widget(self):
        """The sliders, the picture, the last redraw's time and the HJ button (its cost on its label)."""
        import ipywidgets as w
        from IPython.display import display

        span = self.family.family.span
        style = {"description_width": "initial"}
        sx = w.FloatSlider(value=0.0, min=-span, max=span, step=0.05, description=f"{self.family.moving} dx [m]",
                           style=style, continuous_update=True)
        sy = w.FloatSlider(value=0.0, min=-span, max=span, step=0.05, description=f"{self.family.moving} dy [m]",
                           style=style, continuous_update=True)
        picture = w.Image(value=self.frame(0.0, 0.0), format="png")
        timing = w.Label()
        button = w.Button(description="HJ truth for this offset (one HJ solve: about a minute, unless cached)",
                          icon="check", layout=w.Layout(width="auto"))
        out = w.Output()

        def moved(_change=None):
            picture.value = self.frame(sx.value, sy.value)
            timing.value = f"redraw {1e3 * self.seconds[-1]:.0f} ms"

        def solve(_click=None):
            out.clear_output()
            with out:
                cached = self.truth_cached(sx.value, sy.value)
                print(f"{self.family.moving} at ({sx.value:+.2f}, {sy.value:+.2f}) m: "
                      + ("the tube is cached, drawing it" if cached else
                         "solving its HJ tube (about a minute on 2 cores; progress below)"))
                display(self.truth_figure(sx.value, sy.value))
                plt.close("all")

        sx.observe(moved, "value")
        sy.observe(moved, "value")
        button.on_click(solve)
        moved()
        return w.VBox([w.HBox([sx, sy]), picture, w.HBox([timing, button]), out])


def entry_horizons(times, values):
    """The time to go each grid state needs to be in a reach tube's set: where its value, from one
    stored time to the next, crosses 0 (linearly between them); ``nan`` where it never is.

    ``times`` (ascending, ending at the horizon) and ``values`` (one grid per time) are a tube's
    ``times`` and ``values``; ``values[k]`` is the value with ``times[-1] - times[k]`` to go. A state
    already in the set with nothing to go needs 0."""
    import numpy as np

    to_go, h = times[-1] - np.asarray(times)[::-1], np.asarray(values)[::-1]  # h[k]: to_go[k] to go
    first = np.argmax(h < 0, axis=0)  # the first stored horizon at which the state is in the set
    before = np.maximum(first - 1, 0)
    h_before = np.take_along_axis(h, before[None], 0)[0]
    h_first = np.take_along_axis(h, first[None], 0)[0]
    crossing = to_go[before] + (to_go[first] - to_go[before]) * h_before / np.maximum(h_before - h_first, 1e-9)
    need = np.where(first == 0, to_go[0], crossing)
    return np.where((h < 0).any(axis=0), need, np.nan)


class HorizonTubes:
    """Reach tubes of ``F[0,longest] name``, solved once, that answer ``F[0,T] name`` for every
    ``T <= longest``: a slider of ``T`` (and of where a region is) without a solve per position.

    With dynamics and targets that do not change over time, a reach value depends on the time to go
    only, ``h_T(t, x) = h_longest(t + longest - T, x)``: the long tube read at ``t = longest - T`` is
    the BRT of ``F[0,T] name``. ``questions`` maps a key (what a slider picks) to ``(scenario, name)``.
    The constructor solves them all (one progress bar, the disk cache first) and keeps none in memory;
    the tubes store one snapshot every ``time_step`` seconds (the solver's own steps are as small as
    ever), enough for a slider that steps by whole ``time_step``; :meth:`read` takes one from the disk
    cache, the last ``keep`` read kept in memory."""

    def __init__(self, questions: dict, longest: float, time_step: float = 1.0, keep: int = 4):
        import functools

        from . import workers

        self.questions, self.longest = dict(questions), float(longest)
        self.options = {"time_step": float(time_step)}
        workers.solve_all([(sc, self.spec(name), self.options) for sc, name in self.questions.values()],
                          desc=f"{len(self.questions)} tubes of F[0,{self.longest:g}]")
        self.read = functools.lru_cache(maxsize=keep)(self._read)

    def spec(self, name: str) -> str:
        return f"F[0,{self.longest:g}] {name}"

    def _read(self, key):
        """``(tube, need)``: the long tube of ``key`` and the horizon each grid state needs
        (:func:`entry_horizons`)."""
        from . import reach

        sc, name = self.questions[key]
        tube = reach.feasible_set(sc, self.spec(name), progress=False, **self.options)
        return tube, entry_horizons(tube.times, tube.values)

    def brt(self, key, T: float, states):
        """Whether each of ``states`` (shape ``(n, state_dim)``) is in the BRT of ``F[0,T] name``."""
        return self.read(key)[0].contains(states, t=self.longest - T)


def moving_obstacle(case, plans: dict, dt: float = 0.1, margin: float = 0.0):
    """Notebook 08's sliders for a runtime-assurance ``case`` (:class:`stlreach_lite.mpc.Case`): shift its
    obstacle before the start, set its motion (speed, heading, start, duration) and the margin the MILP
    plans around it, and redraw the plan run open loop and by the MPC with barriers
    (:func:`~stlreach_lite.plotting.draw_runtime_case`). ``plans`` maps a margin to its plan and gains one
    MILP solve per new margin; ``margin`` is the slider's first value. Returns ``(box, replay)``: the widget
    (:func:`live_with_status`: each redraw is two closed-loop simulations, seconds) and the function a
    slider calls, which returns the two runs, or ``None`` (and says why) where the obstacle grown by
    ``plan_margin`` leaves no plan to track."""
    import ipywidgets
    import numpy as np

    from . import mpc, plotting, scenarios

    sc = scenarios.get(case.scenario)

    def replay(shift_x=0.0, shift_y=0.0, speed=0.5, heading=-90.0, start=0.0, duration=3.0, plan_margin=0.0):
        a = np.radians(heading)
        motion = mpc.Motion((speed * np.cos(a), speed * np.sin(a)), start, duration, (shift_x, shift_y))
        if plan_margin not in plans:
            plans[plan_margin] = case.plan(margin=plan_margin)
        plan = plans[plan_margin]
        if not plan.feasible:  # grown this much the obstacle closes the way: the MILP says so
            print(f"no plan to track: with {case.obstacle} grown by {plan_margin:g} m the MILP finds the spec "
                  f"{plan.status}")
            return None
        runs = {c: mpc.simulate(sc, plan, {case.obstacle: motion}, dt=dt, controller=c, progress=False)
                for c in ("open_loop", "mpc_cbf")}
        show_png(plotting.draw_runtime_case(sc, runs, case.obstacle, motion.describe()))
        return runs

    o = case.obstacle
    sliders = {"shift_x": (0, -2, 2, 0.25, f"{o} shift x [m]"), "shift_y": (0, -2, 2, 0.25, f"{o} shift y [m]"),
               "speed": (0.5, 0, 1, 0.05, "speed [m/s]"), "heading": (-90, -180, 180, 15, "heading [deg]"),
               "start": (0, 0, 10, 0.1, "starts at [s]"), "duration": (3, 0, 8, 0.5, "moves for [s]"),
               "plan_margin": (margin, 0, 1.5, 0.25, f"plan margin around {o} [m]")}  # value, min, max, step
    box = live_with_status(replay, **{name: ipywidgets.FloatSlider(
        value=v, min=lo, max=hi, step=step, description=label, style={"description_width": "initial"},
        continuous_update=False) for name, (v, lo, hi, step, label) in sliders.items()})
    return box, replay
