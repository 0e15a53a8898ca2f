"""A record's friction force by the PI observer, set against models (thesis 4.3, Table 4.4).

:func:`observe_record` is the pipeline of ``creepgroan observe``: read the record, run the
observer of Eq. 4.4-4.7 with the model's shaft (:func:`~creepgroan.identify.observer.observe`),
segment the observed force into stick and slip (Fig. 4.17) and compare it with the friction
force of each model simulated from the record's initial state
(:func:`~creepgroan.identify.observer.compare_friction`). The result, :class:`Observation`,
follows the result protocol.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from creepgroan.errors import ParameterError
from creepgroan.identify.bristle import prepare_record
from creepgroan.identify.observer import (
    DISCRETIZATIONS,
    OUTPUTS,
    compare_friction,
    default_poles,
    observe,
)
from creepgroan.io.records import read_record
from creepgroan.models import BrakeModel

__all__ = ["Observation", "observe_record"]


@dataclass(frozen=True)
class Observation:
    """The observed friction force of a record and the models' forces against it.

    Attributes
    ----------
    observed : xarray.Dataset
        :func:`~creepgroan.identify.observer.observe`'s output.
    comparison : xarray.Dataset
        :func:`~creepgroan.identify.observer.compare_friction`'s table (dim ``source``).
    """

    observed: xr.Dataset
    comparison: xr.Dataset

    def summary(self) -> str:
        """Poles, settling time, stick fraction and the Table 4.4 rows."""
        obs, table = self.observed, self.comparison
        poles = ", ".join(
            f"{re:.4g}" if im == 0 else f"{re:.4g}{im:+.4g}j"
            for re, im in zip(obs.attrs["poles_real"], obs.attrs["poles_imag"], strict=True)
        )
        stick = np.asarray(obs["stick"].values, dtype=bool)
        conv = np.asarray(obs["converged"].values, dtype=bool)
        settle_ms = 1e3 * obs.attrs["settling_time"]
        fraction = stick[conv].mean() if conv.any() else float("nan")
        tol = float(obs.attrs["stick_tolerance"])
        lines = [
            f"observer poles [rad/s]: {poles}  settling: {settle_ms:.3g} ms"
            f"  stick fraction: {fraction:.3f} (observed |v| < {100 * tol:g} % of r Omega0)",
            f"{'source':<24}{'slip mean [N]':>15}{'stick max [N]':>15}"
            f"{'RMS diff [N]':>14}{'[%]':>8}",
        ]
        for i, src in enumerate(table["source"].values):
            lines.append(
                f"{src!s:<24}{table['slip_mean'].values[i]:>15.2f}"
                f"{table['stick_max'].values[i]:>15.2f}"
                f"{table['rms_difference'].values[i]:>14.2f}"
                f"{100 * table['relative_rms_difference'].values[i]:>8.2f}"
            )
        return "\n".join(lines)

    def to_dataset(self) -> xr.Dataset:
        """The observed force and estimates with the comparison (``comparison_*`` on
        ``source``)."""
        table = self.comparison
        out = self.observed.copy()
        for name in ("slip_mean", "stick_max", "stick_min", "rms_difference"):
            out[f"comparison_{name}"] = table[name]
        out["comparison_relative_rms_difference"] = table["relative_rms_difference"]
        out["comparison_friction_force"] = table["friction_force"]
        return out.assign_coords(source=("source", np.asarray(table["source"].values, dtype=str)))

    def plot(self):
        """Fig. 4.17: the observed force coloured by stick and slip, with the models'."""
        from creepgroan.plot.identify import plot_observed_friction

        return plot_observed_friction(self.observed, self.comparison)


def observe_record(
    data: str | Path | xr.Dataset,
    model: BrakeModel,
    *,
    compare: Sequence[BrakeModel] = (),
    poles: Sequence[complex] | None = None,
    bandwidth: float | None = None,
    gains: str = "place",
    outputs: str = "angle+rate",
    discretization: str = "zoh",
    stick_tolerance: float = 0.1,
    window: str | tuple[float, float] | None = None,
    channels: str | None = None,
) -> Observation:
    """Observe the friction force of a record and compare models with it.

    Parameters
    ----------
    data : str, Path or xarray.Dataset
        The record: a NetCDF result or a rig file (:func:`creepgroan.io.records.read_record`,
        with the channel map ``channels``), or its Dataset.
    model : BrakeModel
        Its shaft is the observer's model.
    compare : sequence of BrakeModel
        Models whose friction force is set against the observed one (default: ``model``).
    poles : sequence of 3 complex, optional
        Observer poles [rad/s].
    bandwidth : float, optional
        Poles at ``-W (1, 1.25, 1.5)`` [rad/s]
        (:func:`~creepgroan.identify.observer.default_poles`).
    gains : {"place", "thesis"}
        Pole placement, or the thesis' gains.
    outputs : {"angle+rate", "angle"}
    discretization : {"zoh", "foh", "bilinear"}
    stick_tolerance : float
        Stick while ``|v_hat| < stick_tolerance r Omega0``, in (0, 1).
    window : str or (float, float), optional
        Time window of the record [s].

    Returns
    -------
    Observation
    """
    if outputs not in OUTPUTS or outputs == "rate":
        raise ParameterError("outputs", f"unknown {outputs!r}; allowed: angle+rate, angle")
    if discretization not in DISCRETIZATIONS:
        allowed = ", ".join(DISCRETIZATIONS)
        raise ParameterError("discretization", f"unknown {discretization!r}; allowed: {allowed}")
    if not (math.isfinite(stick_tolerance) and 0 < stick_tolerance < 1):
        raise ParameterError("stick_tolerance", f"must lie in (0, 1), got {stick_tolerance}")
    if bandwidth is not None and poles is None:
        poles = default_poles(model.structure.shaft, bandwidth)
    if not isinstance(data, xr.Dataset):
        data = read_record(data, channels=channels)
    record = prepare_record(data, model, window=window)
    observed = observe(
        record,
        model,
        poles=poles,
        gains=gains,
        outputs=outputs,
        discretization=discretization,
        stick_tolerance=stick_tolerance,
    )
    names: dict[str, BrakeModel] = {}
    for m in list(compare) or [model]:
        key = m.name or "model"
        while key in names:
            key += "'"
        names[key] = m
    return Observation(observed, compare_friction(observed, names, record))
