"""Writing pictures: one place where a figure is saved and released."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt

from creepgroan.plot.units import show_in_units


def save_figure(fig, path: str, *, dpi: int = 150) -> None:
    """Save a matplotlib figure to ``path``, the format from its suffix, then close it."""
    fmt = Path(path).suffix.lstrip(".").lower() or "png"
    show_in_units(fig)
    try:
        fig.savefig(path, dpi=dpi, format=fmt)
    finally:
        plt.close(fig)
