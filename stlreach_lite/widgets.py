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
