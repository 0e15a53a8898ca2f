"""The result of a robustness study: a Dataset with its summary and picture."""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np
import xarray as xr

__all__ = ["RobustnessResult", "sample_variable"]


def sample_variable(key: str) -> str:
    """The name of the variable holding the samples of the scattered ``key``
    (``shaft.damping`` -> ``sample_shaft_damping``, ``modes[2].alpha`` ->
    ``sample_modes_2_alpha``)."""
    return "sample_" + re.sub(r"[^A-Za-z0-9]+", "_", key).strip("_")


@dataclass(frozen=True)
class RobustnessResult:
    """Probabilities, boundary spreads and sensitivity indices of a robustness study.

    Attributes
    ----------
    dataset : xarray.Dataset
        dims ``speed`` [rad/s] and ``pressure`` [bar] (or ``normal_force`` [N]),
        ``parameter``, ``quantile``, ``bound`` and ``sample``: ``p_region_1`` ... ``_4``,
        ``p_groan``, ``p_history`` with their ``*_ci`` intervals, the quantiles of the
        critical curves (``omega_c23``, ``omega_c12``, ``p_c23``, ``p_c12``), the
        first-order (``s1_*``) and total (``st_*``) Sobol indices, and per parameter its
        samples (:func:`sample_variable`, in the parameter's units; the attributes
        ``nominal_value`` and ``distribution``).
    """

    dataset: xr.Dataset

    @property
    def load(self) -> str:
        return next(d for d in self.dataset.p_groan.dims if d != "speed")

    def to_dataset(self) -> xr.Dataset:
        """The Dataset (what ``--out`` writes)."""
        return self.dataset

    def plot(self):
        """The groan-probability map with its 10/50/90 % contours and the sensitivity bars
        (matplotlib loaded on the call)."""
        from creepgroan.plot.robustness import plot_robustness

        return plot_robustness(self.dataset)

    def summary(self) -> str:
        """What ``creepgroan robustness`` prints."""
        ds = self.dataset
        a = ds.attrs
        load = self.load
        unit = ds[load].attrs.get("units", "")
        n = int(a["base_samples"])
        d = ds.sizes["parameter"]
        lines = [
            f"robustness: {a.get('model_name', '') or 'model'}, {d} scattered "
            f"parameter{'s' if d > 1 else ''}; {a['method']} design, n = {n} "
            f"({n * (d + 2)} samples, {a['sample_maps']} distinct maps of "
            f"{ds.sizes['speed']} x {ds.sizes[load]} cells), seed {a['seed']}"
        ]
        for key, dist in zip(ds.parameter.values, ds.distribution.values, strict=True):
            var = ds[sample_variable(str(key))]
            shown = var.attrs.get("units", "")
            shown = "" if shown in ("", "1") else f" [{shown}]"
            nom = float(var.attrs.get("nominal_value", np.nan))
            lines.append(f"  {key}{shown} ~ {dist}   (model: {nom:.6g})")
        p = ds.p_groan.values
        fin = np.isfinite(p)
        cells = int(fin.sum())
        share = [int((p[fin] >= q).sum()) for q in (0.1, 0.5, 0.9)]
        lines.append(
            f"groan probability (III, or II from stick) over {cells} cells: "
            f">= 10 %: {share[0]}, >= 50 %: {share[1]}, >= 90 %: {share[2]}; "
            f"uncertain (10-90 %): {int(((p[fin] > 0.1) & (p[fin] < 0.9)).sum())}"
        )
        ci = ds.p_groan_ci.values
        width = (ci[..., 1] - ci[..., 0])[fin]
        if width.size:
            lines.append(
                f"  {a['confidence']:g} {a['interval']} intervals: widest "
                f"{width.max():.3f}, from {2 * n} samples per cell"
            )
        ref = float(a["reference_load"])
        k = int(np.argmin(abs(ds[load].values - ref)))
        for name, label in (("omega_c23", "Omega_c23"), ("omega_c12", "Omega_c12")):
            q = ds[f"{name}_quantiles"].values[:, k]
            count = int(ds[f"{name}_count"].values[k])
            lines.append(
                f"{label} at {ref:g} {unit}: 5/50/95 % = "
                + "/".join("-" if not np.isfinite(x) else f"{x:.3g}" for x in q[[0, 2, 4]])
                + f" rad/s ({count} of {2 * n} samples cross it inside the grid)"
            )
        lines.append(
            f"sensitivity (first-order / total Sobol index): groan area, "
            f"Omega_c23 and Omega_c12 at {ref:g} {unit}"
        )
        width = max(len(str(x)) for x in ds.parameter.values)
        for i, key in enumerate(ds.parameter.values):
            parts = [
                f"{_fmt(ds[f's1_{name}'].values[i])} / {_fmt(ds[f'st_{name}'].values[i])}"
                for name in ("groan_area", "omega_c23_ref", "omega_c12_ref")
            ]
            lines.append(f"  {key!s:<{width}}  " + "   ".join(f"{x:<13}" for x in parts))
        if int(ds.n_failed.values.sum()):
            lines.append(
                f"failed cells (excluded): {int(ds.n_failed.values.sum())}; {a['failures']}"
            )
        return "\n".join(lines)


def _fmt(x: float) -> str:
    return "-" if not np.isfinite(x) else f"{x:.2f}"
