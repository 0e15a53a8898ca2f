"""Picture axes in the units the user asked for (``--units MPa,rpm``).

The pictures are drawn in the library's units (bar, rad/s); :func:`show_in_units` then
relabels every axis whose label carries ``[bar]``, or ``[rad/s]`` on a *speed* (not a
torsion rate), and puts its ticks at round values of the shown unit. The data are not
touched, so a picture and its Dataset always agree.
"""

from __future__ import annotations

import contextlib
import contextvars

__all__ = ["DISPLAY", "show_in_units", "units_shown"]

#: ``{library unit: (shown unit, factor)}`` of the current command (empty: as drawn).
DISPLAY: contextvars.ContextVar[dict[str, tuple[str, float]] | None] = contextvars.ContextVar(
    "creepgroan_display_units", default=None
)


@contextlib.contextmanager
def units_shown(units: dict[str, tuple[str, float]]):
    """Within the block, :func:`show_in_units` shows ``units``."""
    token = DISPLAY.set(dict(units))
    try:
        yield
    finally:
        DISPLAY.reset(token)


def _converts(label: str, unit: str) -> bool:
    if f"[{unit}]" not in label:
        return False
    return unit != "rad/s" or "speed" in label.lower()


def show_in_units(fig, units: dict[str, tuple[str, float]] | None = None):
    """Relabel the axes of ``fig`` in ``units`` (default: those of :data:`DISPLAY`).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    units : dict, optional
        ``{library unit: (shown unit, factor)}``; a value ``x`` is shown as ``x * factor``.

    Returns
    -------
    matplotlib.figure.Figure
        ``fig``.
    """
    units = DISPLAY.get() if units is None else units
    if not units:
        return fig
    from matplotlib.ticker import FuncFormatter, MaxNLocator

    class Scaled(MaxNLocator):
        def __init__(self, factor: float) -> None:
            super().__init__(nbins="auto", steps=[1, 2, 2.5, 5, 10])
            self.factor = factor

        def tick_values(self, vmin, vmax):
            return super().tick_values(vmin * self.factor, vmax * self.factor) / self.factor

    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            label = axis.get_label_text()
            for unit, (shown, factor) in units.items():
                if not _converts(label, unit) or axis.get_scale() != "linear":
                    continue
                axis.set_label_text(label.replace(f"[{unit}]", f"[{shown}]"))
                axis.set_major_locator(Scaled(factor))
                axis.set_major_formatter(FuncFormatter(lambda v, _, f=factor: f"{v * f:g}"))
    return fig
