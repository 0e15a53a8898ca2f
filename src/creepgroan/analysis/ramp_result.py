"""The result of a ramp experiment: the transitions of creep groan and the critical values.

Part of :mod:`creepgroan.analysis.ramps`, which re-exports these names.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from creepgroan.analysis.ramp_inputs import QUANTITIES, ramp_schedule

# ---------------------------------------------------------------------------------------------
# result


@dataclass(frozen=True)
class Transition:
    """One start or stop of creep groan.

    Attributes
    ----------
    time : float
        [s].
    kind : str
        ``"start"`` or ``"stop"``.
    leg : str
        ``"up"``, ``"hold"`` or ``"down"``.
    value : float
        The (nominal) ramped input at ``time``, in the quantity's unit.
    """

    time: float
    kind: str
    leg: str
    value: float


@dataclass(frozen=True)
class RampResult:
    """Outcome of :func:`ramp_experiment`.

    Attributes
    ----------
    quantity : str
        ``"pressure"``, ``"speed"`` or ``"normal_force"``.
    units : str
        Unit of the ramped quantity (bar, rad/s, N).
    low, high, ramp_time, hold : float
        The ramp: ``low -> high`` over ``ramp_time`` [s], ``hold`` [s], back to ``low``.
    fixed_quantity : str
        The quantity held (``"speed"`` for load ramps; ``"pressure"`` or ``"normal_force"``
        for speed ramps).
    fixed : float
        Its value (rad/s, bar or N).
    dataset : xarray.Dataset
        The simulation (``docs/dataset-schema.md``), decimated to ``store_rate``.
    time : numpy.ndarray
        Times of ``envelope`` and ``groan`` [s] (those of ``dataset``).
    envelope : numpy.ndarray
        Peak-to-peak of ``dtheta - dtheta_eq`` over the detection window [rad].
    groan : numpy.ndarray of bool
        Samples in creep groan.
    threshold : numpy.ndarray
        Envelope level of groan [rad] (``threshold`` times the stick-slip reference).
    transitions : tuple of Transition
        Every start and stop, in time order.
    critical : dict
        ``{"p_c23": .., "p_c12": ..}`` (``Omega_..`` for speed, ``N_..`` for normal force):
        the detected critical values, NaN where the ramp did not show them.
    critical_time : dict
        The times [s] of those transitions (NaN likewise).
    hopf : float
        II/III boundary from the eigenvalues at the held quantity, in ``[low, high]`` (NaN if
        stability does not change there).
    window : float
        Detection window [s].
    settings : dict
        Further settings (threshold, disturbance, seed, sample rates, rtol).
    """

    quantity: str
    units: str
    low: float
    high: float
    ramp_time: float
    hold: float
    fixed_quantity: str
    fixed: float
    dataset: xr.Dataset = field(repr=False)
    time: np.ndarray = field(repr=False)
    envelope: np.ndarray = field(repr=False)
    groan: np.ndarray = field(repr=False)
    threshold: np.ndarray = field(repr=False)
    transitions: tuple[Transition, ...]
    critical: dict[str, float]
    critical_time: dict[str, float]
    hopf: float
    window: float
    settings: dict = field(default_factory=dict)

    @property
    def symbol(self) -> str:
        return QUANTITIES[self.quantity][1]

    @property
    def c23(self) -> float:
        """The II/III boundary from the ramp (groan starts) [unit]."""
        return self.critical[f"{self.symbol}_c23"]

    @property
    def c12(self) -> float:
        """The I/II boundary from the ramp (groan stops) [unit]."""
        return self.critical[f"{self.symbol}_c12"]

    @property
    def hysteresis(self) -> float:
        """Width of region II along the ramp [unit]: ``c23 - c12`` for a load,
        ``c12 - c23`` for speed; > 0 confirms region II."""
        d = self.c23 - self.c12
        return -d if self.quantity == "speed" else d

    @property
    def duration(self) -> float:
        return 2.0 * self.ramp_time + self.hold

    def ramp_value(self, t):
        """The nominal ramped input at time(s) ``t`` [unit]."""
        return ramp_schedule(self.low, self.high, self.ramp_time, self.hold)(t)

    def summary(self) -> str:
        """What ``creepgroan ramp`` prints (:meth:`lines`)."""
        return "\n".join(self.lines())

    def lines(self) -> list[str]:
        """What ``creepgroan ramp`` prints: one line per critical value, then the width."""
        u = self.units
        out = []
        for key, what, kind in self._critical_meaning():
            v = self.critical[key]
            text = "not detected" if math.isnan(v) else f"{v:.4g} {u}"
            out.append(f"{key}: {text}  (groan {kind}s, {what})")
        h = self.hysteresis
        hopf = "n/a" if math.isnan(self.hopf) else f"{self.hopf:.4g} {u}"
        htext = "n/a" if math.isnan(h) else f"{h:.4g} {u}"
        out.append(f"hysteresis: {htext}  (Hopf point from eigenvalues: {hopf})")
        return out

    def _critical_meaning(self):
        s = self.symbol
        if self.quantity == "speed":
            return [
                (f"{s}_c12", "up leg, I/II boundary", "stop"),
                (f"{s}_c23", "down leg, II/III boundary", "start"),
            ]
        return [
            (f"{s}_c23", "up leg, II/III boundary", "start"),
            (f"{s}_c12", "down leg, I/II boundary", "stop"),
        ]

    def to_dataset(self) -> xr.Dataset:
        """The simulation plus the detection, ready for :func:`~creepgroan.write_netcdf`.

        Adds ``ramp_value`` (nominal ramped input), ``torsion_oscillation``
        (``dtheta - dtheta_eq``, rad), ``envelope`` and ``groan_threshold`` (rad), ``groan``
        (flag), the critical values and ``hysteresis`` and ``hopf_<quantity>`` as scalar
        variables with units, the transitions on a ``transition`` dimension, and ``ramp.*``
        attributes.
        """
        ds = self.dataset.copy()
        u = self.units
        qname = QUANTITIES[self.quantity][2]
        t = ds["time"].values
        ds["ramp_value"] = (
            "time",
            self.ramp_value(t),
            {"units": u, "long_name": f"nominal ramped {qname}"},
        )
        ds["torsion_oscillation"] = (
            "time",
            ds["torsion_angle"].values - ds["torsion_equilibrium"].values,
            {"units": "rad", "long_name": "torsion oscillation dtheta - dtheta_eq"},
        )
        ds["envelope"] = (
            "time",
            self.envelope,
            {
                "units": "rad",
                "long_name": "peak-to-peak of dtheta - dtheta_eq over the detection window",
                "window": self.window,
            },
        )
        ds["groan_threshold"] = (
            "time",
            self.threshold,
            {"units": "rad", "long_name": "envelope level of creep groan"},
        )
        ds["groan"] = ("time", self.groan.astype(bool), {"long_name": "creep groan detected"})
        for key, what, kind in self._critical_meaning():
            ds[key] = (
                (),
                float(self.critical[key]),
                {
                    "units": u,
                    "long_name": f"{qname} where groan {kind}s ({what})",
                    "time": float(self.critical_time[key]),
                    "time_units": "s",
                },
            )
        ds["hysteresis"] = (
            (),
            float(self.hysteresis),
            {"units": u, "long_name": "width of region II along the ramp"},
        )
        ds[f"hopf_{self.quantity}"] = (
            (),
            float(self.hopf),
            {"units": u, "long_name": "II/III boundary from the Jacobian's eigenvalues"},
        )
        ds["transition_time"] = (
            "transition",
            np.array([tr.time for tr in self.transitions], dtype=float),
            {"units": "s", "long_name": "time of a start or stop of groan"},
        )
        ds["transition_value"] = (
            "transition",
            np.array([tr.value for tr in self.transitions], dtype=float),
            {"units": u, "long_name": f"nominal {qname} at the transition"},
        )
        ds["transition_kind"] = (
            "transition",
            np.array([f"{tr.kind} {tr.leg}" for tr in self.transitions], dtype=str),
            {"long_name": "start/stop and leg (up, hold, down)"},
        )
        ds.attrs.update(
            {
                "ramp.quantity": self.quantity,
                "ramp.units": u,
                "ramp.low": float(self.low),
                "ramp.high": float(self.high),
                "ramp.ramp_time": float(self.ramp_time),
                "ramp.hold": float(self.hold),
                "ramp.fixed_quantity": self.fixed_quantity,
                "ramp.fixed": float(self.fixed),
                "ramp.fixed_units": QUANTITIES[self.fixed_quantity][0],
                "ramp.window": float(self.window),
            }
        )
        ds.attrs.update({f"ramp.{k}": v for k, v in self.settings.items()})
        return ds

    def plot(self, **kwargs):
        """The thesis' picture (Fig. 3.24/3.25): see :func:`creepgroan.plot.ramps.plot_ramp`."""
        from creepgroan.plot.ramps import plot_ramp

        return plot_ramp(self, **kwargs)


def _leg(t: float, ramp_time: float, hold: float) -> str:
    if t < ramp_time:
        return "up"
    if t < ramp_time + hold:
        return "hold"
    return "down"


def _critical(quantity: str, events: list[Transition]) -> dict[str, Transition | None]:
    """The transitions that mark the critical values (None where the ramp shows none)."""
    s = QUANTITIES[quantity][1]
    if quantity == "speed":
        # up from low: groan (region III) stops at the I/II boundary; down: starts at II/III
        stops_up = [e for e in events if e.kind == "stop" and e.leg == "up"]
        starts_down = [e for e in events if e.kind == "start" and e.leg == "down"]
        c12 = stops_up[-1] if stops_up else None
        c23 = starts_down[0] if starts_down else None
    else:
        # up from low (region I): starts at the II/III boundary; down: stops at I/II
        starts_up = [e for e in events if e.kind == "start" and e.leg == "up"]
        stops_down = [e for e in events if e.kind == "stop" and e.leg == "down"]
        c23 = starts_up[0] if starts_up else None
        c12 = stops_down[-1] if stops_down else None
    return {f"{s}_c23": c23, f"{s}_c12": c12}
