"""Pictures of the averaging method (thesis Fig. 3.17 and 3.19)."""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.figure import Figure


def plot_slip_amplitude_orders(
    sweep: xr.Dataset, *, speed_index: int = 0, simulated: tuple | None = None
) -> Figure:
    """Slip-cycle amplitude over normal force for each truncation order (Fig. 3.17).

    Parameters
    ----------
    sweep : xarray.Dataset
        From :func:`creepgroan.analysis.averaging.averaging_sweep`.
    speed_index : int
        Which speed of the sweep to draw.
    simulated : (normal_force, amplitude), optional
        Numerical results [N], [rad] drawn as markers.
    """
    fig = Figure(figsize=(6.5, 4.2), layout="constrained")
    ax = fig.add_subplot()
    n = sweep.normal_force.values
    for k, order in enumerate(sweep.order.values):
        amp = sweep.slip_amplitude.values[k, speed_index]
        ax.plot(n, amp, lw=1.0, label=f"order {int(order)}")
    ax.plot(
        n,
        sweep.slip_amplitude_exact.values[speed_index],
        color="k",
        lw=1.8,
        label="full exponential",
    )
    if simulated is not None:
        ax.plot(*simulated, "o", color="#c62828", ms=4, label="numerical")
    ax.set_xlabel("normal force N [N]")
    ax.set_ylabel("slip limit cycle amplitude [rad]")
    w = float(sweep.speed.values[speed_index])
    ax.set_title(f"averaging method, speed {w:g} rad/s")
    ax.legend(fontsize=8)
    return fig


def plot_analytic_boundary(sweep: xr.Dataset, groan_map: xr.Dataset | None = None) -> Figure:
    """Analytic I/II boundary (Eq. 3.38) and Hopf curve over the numerical map (Fig. 3.19)."""
    from creepgroan.plot.maps import plot_map

    if groan_map is not None:
        fig = plot_map(groan_map, title="analytic boundaries over the numerical map")
        ax = fig.axes[0]
    else:
        fig = Figure(figsize=(7.0, 5.0), layout="constrained")
        ax = fig.add_subplot()
    s = sweep.speed.values
    ax.plot(
        s,
        sweep.boundary_normal_force_exact.values,
        color="k",
        lw=1.8,
        label="analytic I/II (averaging)",
    )
    ax.plot(s, sweep.hopf_normal_force.values, color="k", lw=1.2, ls=":", label="analytic Hopf")
    ax.set_xlabel(r"motor speed $\Omega_0$ [rad/s]")
    ax.set_ylabel("normal force N [N]")
    ax.legend(fontsize=8, loc="upper left")
    finite = np.isfinite(sweep.boundary_normal_force_exact.values)
    if groan_map is None and finite.any():
        ax.set_ylim(0, 1.2 * np.nanmax(sweep.hopf_normal_force.values))
    return fig
