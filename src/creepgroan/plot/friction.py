"""Steady-state friction curves of the laws (thesis Fig. 3.12)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from creepgroan.friction import FrictionLaw


def plot_friction_curves(
    laws: dict[str, FrictionLaw], normal_force: float, v_max: float, *, title: str | None = None
) -> Figure:
    """Friction coefficient ``F_R / N`` at steady sliding over the sliding velocity.

    Parameters
    ----------
    laws : dict
        Label -> friction law.
    normal_force : float
        [N] (the curves are divided by it).
    v_max : float
        Largest sliding velocity [m/s]; the curves span ``[-v_max, v_max]``.
    """
    fig = Figure(figsize=(6.5, 4.2), layout="constrained")
    ax = fig.add_subplot()
    v = np.linspace(-v_max, v_max, 2001)
    v = v[v != 0.0]
    for label, law in laws.items():
        mu = np.asarray(law.steady_friction(v, normal_force)) / normal_force
        ax.plot(v, mu, lw=1.5, label=label)
    ax.axhline(0, color="0.6", lw=0.6)
    ax.axvline(0, color="0.6", lw=0.6)
    ax.set_xlabel("sliding velocity v [m/s]")
    ax.set_ylabel(r"friction coefficient $F_R / N$")
    ax.set_title(title or "steady-state friction curves")
    ax.legend(fontsize=8)
    return fig
