"""The eigenvalues of steady sliding in the complex plane (the stability of thesis 3.2, 5.x)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure


def plot_eigenvalues(result) -> Figure:
    """The Jacobian's eigenvalues at the equilibrium; the unstable half-plane shaded.

    Parameters
    ----------
    result : creepgroan.analysis.stability.Stability

    Returns
    -------
    matplotlib.figure.Figure
    """
    lam = np.asarray(result.eigenvalues)
    fig = Figure(figsize=(6.0, 4.5), layout="constrained")
    ax = fig.add_subplot()
    ax.axvspan(0.0, max(1.0, 1.1 * float(np.abs(lam.real).max())), color="0.92")
    ax.axvline(0.0, color="0.5", lw=0.8)
    colours = np.where(lam.real > 0, "tab:red", "tab:blue")
    ax.scatter(lam.real, lam.imag / (2 * np.pi), c=colours, marker="x")
    ax.set_xscale("symlog", linthresh=1.0)
    ax.set_xlabel("real part [1/s]")
    ax.set_ylabel("imaginary part / 2 pi [Hz]")
    verdict = "stable" if result.stable else "unstable"
    ax.set_title(f"steady sliding at {result.speed:g} rad/s, {result.normal_force:g} N: {verdict}")
    return fig
