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


class MovingRegionView:
    """Two sliders drag a region (``family.moving``) while a family's learned feasible set
    ``{h_theta(t, x, c) < 0}`` (light) and its certified part ``{h_theta < -delta}`` (dark) redraw on the
    ``(p_x, p_y)`` plane at rest: the network on ``points^2`` states (by default finer than the
    family's HJ grid), each cell's pixels taken from one of three copies of a map drawn once (plain,
    tinted learned, tinted certified) and sent as a PNG: no matplotlib in the loop, so that a move
    redraws at once. The button solves
    the HJ tube for the current offset (:class:`~stlreach_lite.families.TubeFamily`) and draws it beside.

    ``frame(dx, dy)`` is what a slider move runs (call it directly to test it); ``seconds`` keeps how
    long each took, network and image included (the browser's drawing is not counted)."""

    COLORS = {"learned": (70, 130, 230), "certified": (20, 50, 150), "moving": (214, 39, 40)}

    def __init__(self, sc, family, t: float = 0.0, points: int = 61, pixels: int = 6):
        import numpy as np

        self.sc, self.family, self.t, self.points, self.pixels = sc, family, float(t), points, pixels
        xmin, xmax, ymin, ymax = sc.position_bounds
        self.xs, self.ys = np.linspace(xmin, xmax, points), np.linspace(ymin, ymax, points)
        gx, gy = np.meshgrid(self.xs, self.ys[::-1])  # image rows from the top
        self.states = np.column_stack([gx.ravel(), gy.ravel(), np.zeros((gx.size, sc.state_dim - 2))])
        # per class of cell (0 infeasible, 1 learned, 2 certified) its pixels, flattened: a frame indexes them
        tinted = [self._map_without_moving()]
        for name, alpha in (("learned", 0.45), ("certified", 0.7)):  # a certified cell is learned too
            tinted.append((1 - alpha) * tinted[-1] + alpha * np.array(self.COLORS[name], np.float32))
        p = self.pixels  # axes: class, cell row, pixel row in it, cell column, pixel column in it, rgb
        self._tinted = np.stack(tinted).astype(np.uint8).reshape(3, points, p, points, p, 3)
        self.seconds: list[float] = []
        self.truth = None  # the TubeFamily behind the button, made on first use

    def _map_without_moving(self):

        import numpy as np

        from .plotting import draw_map

        size = self.points * self.pixels
        fig = plt.figure(figsize=(size / 100, size / 100), dpi=100)
        ax = fig.add_axes((0, 0, 1, 1))
        draw_map(self.sc.without(self.family.moving), ax, labels=True)
        ax.set_axis_off()
        fig.canvas.draw()
        rgb = np.asarray(fig.canvas.buffer_rgba())[..., :3].astype(np.float32)
        plt.close(fig)
        return rgb[:size, :size]

    def _pixel_box(self, box):
        xmin, xmax, ymin, ymax = self.sc.position_bounds
        size = self.points * self.pixels
        col = lambda x: int(round((x - xmin) / (xmax - xmin) * size))  # noqa: E731
        row = lambda y: int(round((ymax - y) / (ymax - ymin) * size))  # noqa: E731
        return slice(max(0, row(box.hi[1])), min(size, row(box.lo[1]))), slice(max(0, col(box.lo[0])),
                                                                               min(size, col(box.hi[0])))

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
        image = np.where(which == 2, tinted[2], np.where(which == 1, tinted[1], tinted[0])).reshape(size, size, 3)
        rows, cols = self._pixel_box(self.sc.regions[self.family.moving].shifted((dx, dy)))
        image[rows, cols] = 0.4 * image[rows, cols] + 0.6 * np.array(self.COLORS["moving"], np.float32)
        buffer = io.BytesIO()
        Image.fromarray(image).save(buffer, format="png", compress_level=1)
        self.seconds.append(time.perf_counter() - start)
        return buffer.getvalue()

    def truth_figure(self, dx: float = 0.0, dy: float = 0.0):
        """The HJ tube's zero level for the current offset over the learned and certified sets."""
        from .families import TubeFamily
        from .plotting import draw_map, draw_zero_level
        from .tube import slice_of

        if self.truth is None:
            self.truth = TubeFamily(self.sc, self.family.spec, self.family.moving)
        tube = self.truth.tube((dx, dy))
        moved = self.sc.moved({self.family.moving: (dx, dy)})
        fig, ax = plt.subplots(figsize=(5, 5))
        draw_map(moved, ax)
        rest = {name: 0.0 for name in tube.state_names[2:]}
        learned = slice_of(lambda x, s: self.family.value(x, s, (dx, dy)), self.t, tube.state_names, self.xs,
                           self.ys, rest)
        draw_zero_level(ax, learned, label="learned", colors="tab:blue", fill=True)
        certified = type(learned)(learned.x, learned.y, learned.values + self.family.margin_at(self.t), learned.xlabel,
                                  learned.ylabel)
        draw_zero_level(ax, certified, label="certified", colors="navy", linestyles="--")
        draw_zero_level(ax, tube.slice(self.t, **rest), label="HJ truth", colors="k")
        ax.legend(loc="upper right", fontsize=8)
        ax.set_title(f"{self.family.moving} by ({dx:+.2f}, {dy:+.2f}) m, t = {self.t:g} s")
        return fig

    def widget(self):
        """The sliders, the picture, the last redraw's time and the HJ button."""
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
        button = w.Button(description="HJ truth for this offset", icon="check", layout=w.Layout(width="auto"))
        out = w.Output()

        def moved(_change=None):
            picture.value = self.frame(sx.value, sy.value)
            timing.value = f"redraw {1e3 * self.seconds[-1]:.0f} ms"

        def solve(_click=None):
            out.clear_output()
            with out:
                display(self.truth_figure(sx.value, sy.value))
                plt.close("all")

        sx.observe(moved, "value")
        sy.observe(moved, "value")
        button.on_click(solve)
        moved()
        return w.VBox([w.HBox([sx, sy]), w.HBox([picture, out]), w.HBox([timing, button])])
