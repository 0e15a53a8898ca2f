"""The branch of periodic orbits as a result: summary(), to_dataset(), plot()."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from creepgroan.analysis.continuation.events import EVENT_KINDS

#: Printed names of the special points.
EVENT_LABELS = {
    "hopf": "hopf",
    "grazing": "grazing",
    "fold": "fold",
    "period_doubling": "period doubling",
    "torus": "torus",
}


@dataclass(frozen=True)
class Branch:
    """Periodic orbits along one parameter, from the Hopf point of steady sliding.

    Attributes
    ----------
    parameter_name : str
        ``speed``, ``pressure``, ``normal_force`` or a model-file key.
    unit : str
    parameter, period, amplitude, min_speed : ndarray (k,)
        Parameter value, period [s], peak-to-peak torsion angle [rad], least sliding
        velocity over the orbit [m/s]; row 0 is the Hopf point (amplitude 0), except on a
        branch of stick-slip orbits of a set-valued law (no Hopf point: ``hopf`` is NaN).
    stable : ndarray of bool (k,)
    multipliers : ndarray complex (k, n)
        Floquet multipliers by decreasing modulus.
    trivial_error : ndarray (k,)
        ``|mu_trivial - 1|``: the accuracy of the monodromy matrix.
    hopf : float
        Parameter value of the Hopf point.
    hopf_frequency : float
        ``omega_H / (2 pi)`` [Hz].
    events : dict
        ``fold``, ``grazing``, ``period_doubling``, ``torus``: lists of dicts with
        ``parameter``, ``period``, ``amplitude``.
    fixed : dict
        The operating values held (``speed`` [rad/s], ``pressure`` [bar] or ``normal_force`` [N]).
    model_name : str
    bounds : tuple of float
        The parameter range asked for.
    seconds : float
        Wall time of the continuation.
    """

    parameter_name: str
    unit: str
    parameter: np.ndarray
    period: np.ndarray
    amplitude: np.ndarray
    min_speed: np.ndarray
    stable: np.ndarray
    multipliers: np.ndarray
    trivial_error: np.ndarray
    hopf: float
    hopf_frequency: float
    events: dict = field(default_factory=dict)
    fixed: dict = field(default_factory=dict)
    model_name: str = ""
    bounds: tuple[float, float] = (float("nan"), float("nan"))
    seconds: float = float("nan")

    def held(self) -> str:
        """The operating values held, with their units (``speed 0.2 rad/s``)."""
        units = {"speed": "rad/s", "pressure": "bar", "normal_force": "N"}
        return ", ".join(f"{k} {v:g} {units.get(k, '')}".strip() for k, v in self.fixed.items())

    def first(self, kind: str) -> float:
        """Parameter value of the first special point ``kind`` (NaN where absent)."""
        if kind == "hopf":
            return self.hopf
        found = self.events.get(kind, [])
        return float(found[0]["parameter"]) if found else float("nan")

    def summary(self) -> str:
        """What ``creepgroan continuation`` prints."""
        held = self.held()
        unit = f" {self.unit}"
        lines = [
            f"branch of periodic orbits along {self.parameter_name}"
            + (f" at {held}" if held else "")
            + f": {self.parameter.size} orbits",
            f"hopf: {self.parameter_name} = {self.hopf:.6g}{unit}, {self.hopf_frequency:.4g} Hz"
            if np.isfinite(self.hopf)
            else "hopf: none (a branch of stick-slip orbits, started from a simulated cycle)",
        ]
        for kind in ("grazing", "fold", "period_doubling", "torus"):
            found = self.events.get(kind, [])
            label = EVENT_LABELS[kind]
            if not found:
                if kind in ("grazing", "fold"):
                    lines.append(f"{label}: none on the branch")
                continue
            for ev in found:
                extra = " (I/II boundary)" if kind == "fold" and self._fold_is_boundary(ev) else ""
                lines.append(
                    f"{label}: {self.parameter_name} = {ev['parameter']:.6g}{unit}, "
                    f"amplitude {ev['amplitude']:.4g} rad, period {ev['period']:.6g} s{extra}"
                )
        n_st = int(np.count_nonzero(self.stable))
        lines.append(
            f"stable orbits: {n_st} of {self.stable.size}; largest |mu_trivial - 1| "
            f"{np.nanmax(self.trivial_error):.1e}"
        )
        return "\n".join(lines)

    def _fold_is_boundary(self, ev: dict) -> bool:
        if "boundary" in ev:  # set by the stick-slip branches of set-valued laws
            return bool(ev["boundary"])
        k = int(ev.get("index", -1))
        if k < 0 or k + 2 >= self.stable.size:
            return False
        return bool(self.stable[k + 2] != self.stable[k])

    def to_dataset(self) -> xr.Dataset:
        """The branch by orbit (dim ``point``) and multiplier (dim ``multiplier``)."""
        unit = self.unit
        ds = xr.Dataset(
            {
                "period": ("point", self.period, {"units": "s"}),
                "amplitude": (
                    "point", self.amplitude,
                    {"units": "rad", "long_name": "peak-to-peak torsion angle"},
                ),
                "min_relative_speed": (
                    "point", self.min_speed,
                    {"units": "m/s", "long_name": "least sliding velocity over the orbit"},
                ),
                "stable": ("point", self.stable.astype(np.int8), {"flag_values": "0 1",
                           "flag_meanings": "unstable stable"}),
                "multiplier_real": (("point", "multiplier"), self.multipliers.real, {"units": "1"}),
                "multiplier_imag": (("point", "multiplier"), self.multipliers.imag, {"units": "1"}),
                "trivial_multiplier_error": ("point", self.trivial_error, {"units": "1"}),
            },
            coords={
                "point": ("point", np.arange(self.parameter.size)),
                # the continued parameter labels the orbits (a map load is a coordinate too)
                self.parameter_name: ("point", self.parameter, {"units": unit}),
            },
        )  # fmt: skip
        ds.attrs.update(
            {
                "title": f"periodic orbits along {self.parameter_name}",
                "model_name": self.model_name,
                "parameter": self.parameter_name,
                "parameter_units": unit,
                "hopf": self.first("hopf"),
                "grazing": self.first("grazing"),
                "fold": self.first("fold"),
                "period_doubling": self.first("period_doubling"),
                "torus": self.first("torus"),
                "hopf_frequency": self.hopf_frequency,
                "range": np.asarray(self.bounds, dtype=float),
                **{f"fixed_{k}": float(v) for k, v in self.fixed.items()},
            }
        )
        for kind in EVENT_KINDS:
            vals = [ev["parameter"] for ev in self.events.get(kind, [])]
            ds.attrs[f"{kind}_all"] = np.asarray(vals, dtype=float)
        return ds

    def plot(self):
        """Amplitude over the parameter, stable solid, unstable dashed (matplotlib on call)."""
        from creepgroan.plot.continuation import plot_branch

        return plot_branch(self)
