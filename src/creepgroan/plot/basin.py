"""The basin boundary of region II in the phase plane (thesis Fig. 3.5)."""

from __future__ import annotations

import xarray as xr
from matplotlib.figure import Figure


def plot_basin(ds: xr.Dataset) -> Figure:
    """Critical trajectory (red, dashed), critical point, stick line and the stick-slip cycle."""
    fig = Figure(figsize=(6.5, 4.8), layout="constrained")
    ax = fig.add_subplot()
    w = ds.attrs["speed"]
    if ds.sizes["cycle_sample"]:
        ax.plot(ds.cycle_angle, ds.cycle_rate, color="#1565c0", lw=1.4, label="stick-slip cycle")
    ax.plot(
        ds.boundary_angle,
        ds.boundary_rate,
        color="#c62828",
        ls="--",
        lw=1.6,
        label="boundary between the attractors (Eq. 3.13)",
    )
    ax.plot([ds.attrs["critical_angle"]], [w], "o", color="#c62828", label="critical point")
    ax.axhline(w, color="0.4", lw=0.8, ls=":", label=r"stick line $\Delta\dot\theta = \Omega_0$")
    ax.plot([ds.attrs["critical_angle"]], [0.0], "x", color="k", label="equilibrium")
    ax.set_xlabel(r"torsion angle $\Delta\theta$ [rad]")
    ax.set_ylabel(r"torsion rate $\Delta\dot\theta$ [rad/s]")
    region = "II" if ds.attrs["region"] == 2 else "I"
    ax.set_title(f"{ds.attrs.get('model_name', '')}: basin boundary (region {region})")
    ax.legend(fontsize=8, loc="lower left")
    return fig
