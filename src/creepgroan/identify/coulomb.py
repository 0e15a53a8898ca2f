"""Coulomb friction coefficients from the geometry of a measured stick-slip cycle (Eq. 4.1).

Thesis 4.1: with the structure known (Table 4.1: ``I``, ``k_theta``, ``d_theta``, ``r``), the
static and kinetic friction coefficients follow from the limit cycle in the phase plane
(``dtheta``, ``dtheta_dot``), Fig. 4.1. While sticking the disk rests, ``dtheta_dot = Omega0``:
the cycle runs along a horizontal line from the angle ``dtheta_1`` where it enters the stick to
``dtheta_2`` where it leaves it. In slip the friction torque is constant, ``mu_d N r``, and the
shaft oscillates about ``c = mu_d N r / k_theta``; for small damping the slip arc is a circle
(in ``dtheta``, ``dtheta_dot / omega``) about ``c``, so the stick segment lies symmetrically
about it and

    mu_s - mu_d = (dtheta_2 - dtheta_1) k_theta / (2 N r),                          (4.1)
    mu_d = (dtheta_2 + dtheta_1) k_theta / (2 N r).

Measuring ``dtheta_1`` and ``dtheta_2``. A threshold on noisy rates places the transitions to
a fraction of a millisecond, which at ``Omega0 = 0.1 rad/s`` is several percent of the stick
displacement. Instead, as Fig. 4.1 draws it, each slip arc is fitted by least squares (the free
motion of the shaft under a constant friction torque, thesis Eq. 3.6 with damping):

    dtheta(t) = c + exp(-delta tau) (A cos(omega_d tau) + B sin(omega_d tau)),
    tau = t - t_release,

with ``omega_d`` and ``delta`` common to all arcs (variable projection: ``c, A, B`` per arc are
linear), and each stick phase by a straight line ``dtheta = alpha + beta t`` (``beta`` the
torsion rate while sticking, ``Omega0`` on a rigid carrier). ``dtheta_2`` and ``dtheta_1`` are
where the arcs before and after a stick phase reach its rate ``beta``, i.e. where they meet the
stick segment of the phase portrait. The arc fits use the samples more than
:data:`ARC_MARGIN` away from the segmentation's transition times, so their uncertainty does not
enter.

Two estimates (``method``):

* ``"eq4.1"``: the thesis' formulas with the measured ``dtheta_1``, ``dtheta_2`` (needs only
  ``k_theta``, ``r`` and ``N``). Damping makes the arc a decaying spiral, so the entry angle
  ``dtheta_1`` lies closer to the centre than the mirror image of ``dtheta_2``: Eq. 4.1
  under-estimates ``mu_s - mu_d`` and over-estimates ``mu_d``. :func:`eq41_prediction` gives
  this bias in closed form for the 1-DOF Coulomb cycle (thesis Eq. 3.6-3.7 with damping):
  at 0.1 rad/s, 9 bar on the idealized rig (damping ratio 2.2 %) Eq. 4.1 gives ``mu_d`` 0.4 %
  high and ``mu_s - mu_d`` 10 % low.
* ``"slip-arc"``: the exact relations of the piecewise-linear model: ``mu_d = c k_theta /
  (N r)`` from the fitted centre of each arc, and ``mu_s`` from the break-away condition
  ``k_theta dtheta_2 + d_theta beta + I dtheta_dd = mu_s N r`` (the torque the contact holds
  at the moment it lets go, Eq. 3.3 with errata 2). Free of the small-damping
  assumption; needs ``d_theta`` and ``I``. The inertia term matters on a rig whose pads sit on
  a compliant carrier (the 2-DOF model, Eq. 3.14-3.15): while sticking, disk and pads vibrate
  together on the carrier, and at break-away ``I dtheta_dd`` is 0.6-1.2 N m on the idealized
  rig against ``(mu_s - mu_d) N r`` = 4.8 N m at 9 bar. Since the disk surface moves with the
  pads, ``r dtheta_dd = -xdd``: it is read from the pad acceleration just before break-away
  (left out without a ``pad_acceleration`` channel). Eq. 4.1 cannot see it: on the 2-DOF
  model it under-estimates ``mu_s - mu_d`` by a further ~20 % (see ``docs/measurements.md``).

Both report the mean over the complete cycles and the spread (standard deviation) of the
per-cycle values.

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize
import xarray as xr

from creepgroan.errors import ParameterError
from creepgroan.friction.coulomb import Coulomb
from creepgroan.models import BAR, BrakeModel
from creepgroan.signals.events import Segmentation, segment_stick_slip

__all__ = [
    "ARC_MARGIN",
    "METHODS",
    "CoulombIdentification",
    "coulomb_cycle_1dof",
    "eq41_prediction",
    "identify_coulomb",
]

#: Estimates of :func:`identify_coulomb`.
METHODS = ("eq4.1", "slip-arc")

#: Samples closer than this to a detected transition are left out of the fits [s].
ARC_MARGIN = 5e-4

#: Fewest samples of a slip arc or stick phase used in a fit.
MIN_SAMPLES = 8


# ---------------------------------------------------------------------------------------------
# closed form of the 1-DOF Coulomb cycle (thesis 3.1.1)


def _free_motion(y0: float, v0: float, omega0: float, delta: float, tau):
    """Damped free oscillation ``y'' + 2 delta y' + omega0^2 y = 0``: (y, y')."""
    wd = math.sqrt(omega0 * omega0 - delta * delta)
    e = np.exp(-delta * np.asarray(tau, dtype=float))
    c, s = np.cos(wd * tau), np.sin(wd * tau)
    b = (v0 + delta * y0) / wd
    y = e * (y0 * c + b * s)
    dy = e * (v0 * c - (omega0 * omega0 * y0 + delta * v0) / wd * s)
    return y, dy


def coulomb_cycle_1dof(
    inertia: float,
    stiffness: float,
    damping: float,
    radius: float,
    normal_force: float,
    speed: float,
    mu_static: float,
    mu_dynamic: float,
) -> dict[str, float]:
    """The stick-slip limit cycle of the 1-DOF Coulomb model in closed form.

    Thesis Eq. 3.4-3.7 with damping (errata 2: the stick holds while ``|k_theta dtheta +
    d_theta dtheta_dot| <= mu_s N r``). The stick ends at ``dtheta_2 = (mu_s N r - d_theta
    Omega0) / k_theta`` with ``dtheta_dot = Omega0``; the slip is the damped free oscillation
    about ``c = mu_d N r / k_theta`` until ``dtheta_dot`` is back at ``Omega0``, at ``dtheta_1``.

    Parameters
    ----------
    inertia, stiffness, damping, radius
        ``I`` [kg m^2], ``k_theta`` [N m/rad], ``d_theta`` [N m s/rad], ``r`` [m].
    normal_force : float
        ``N`` [N].
    speed : float
        ``Omega0`` [rad/s], > 0.
    mu_static, mu_dynamic : float
        ``mu_s > mu_d``.

    Returns
    -------
    dict
        ``exit_angle`` (``dtheta_2``) and ``entry_angle`` (``dtheta_1``) [rad], ``centre`` (``c``)
        [rad], ``slip_time`` and ``stick_time`` [s], ``period`` [s].

    Raises
    ------
    ParameterError
        When the slip never returns to stick (no stick-slip cycle: too much damping or too
        little ``mu_s - mu_d``).
    """
    if not speed > 0:
        raise ParameterError("speed", f"must be > 0 rad/s, got {speed!r}")
    omega0 = math.sqrt(stiffness / inertia)
    delta = damping / (2.0 * inertia)
    if delta >= omega0:
        raise ParameterError("shaft.damping", "over-critical damping: no oscillating slip phase")
    c = mu_dynamic * normal_force * radius / stiffness
    exit_angle = (mu_static * normal_force * radius - damping * speed) / stiffness
    y0 = exit_angle - c
    wd = math.sqrt(omega0 * omega0 - delta * delta)
    # the rate falls below Omega0 at once and comes back to it within about one period
    tau = np.linspace(0.0, 2.0 * (2.0 * math.pi / wd), 40001)[1:]
    _, dy = _free_motion(y0, speed, omega0, delta, tau)
    g = dy - speed
    sign = np.flatnonzero((g[:-1] < 0) & (g[1:] >= 0))
    if sign.size == 0:
        raise ParameterError(
            "friction", "the slip does not return to stick: no stick-slip cycle at this point"
        )
    i = int(sign[0])
    t_slip = scipy.optimize.brentq(
        lambda s: float(_free_motion(y0, speed, omega0, delta, s)[1]) - speed,
        tau[i],
        tau[i + 1],
        xtol=1e-15,
    )
    y1, _ = _free_motion(y0, speed, omega0, delta, t_slip)
    entry_angle = c + float(y1)
    t_stick = (exit_angle - entry_angle) / speed
    return {
        "exit_angle": float(exit_angle),
        "entry_angle": float(entry_angle),
        "centre": float(c),
        "slip_time": float(t_slip),
        "stick_time": float(t_stick),
        "period": float(t_slip + t_stick),
    }


def eq41_prediction(
    model: BrakeModel, speed: float, normal_force: float, mu_static: float, mu_dynamic: float
) -> dict[str, float]:
    """What Eq. 4.1 returns for the exact 1-DOF Coulomb cycle: its small-damping bias.

    Parameters
    ----------
    model : BrakeModel
        Its shaft (``I``, ``k_theta``, ``d_theta``, ``r``) is used.
    speed : float
        ``Omega0`` [rad/s].
    normal_force : float
        ``N`` [N].
    mu_static, mu_dynamic : float
        The true coefficients.

    Returns
    -------
    dict
        ``mu_dynamic`` and ``delta_mu`` as Eq. 4.1 gives them, their relative errors
        ``mu_dynamic_bias`` and ``delta_mu_bias`` (estimate / true - 1), and the cycle of
        :func:`coulomb_cycle_1dof`.
    """
    sh = model.structure.shaft
    cyc = coulomb_cycle_1dof(
        sh.inertia, sh.stiffness, sh.damping, sh.radius, normal_force, speed, mu_static, mu_dynamic
    )
    scale = sh.stiffness / (2.0 * normal_force * sh.radius)
    mu_d = (cyc["exit_angle"] + cyc["entry_angle"]) * scale
    dmu = (cyc["exit_angle"] - cyc["entry_angle"]) * scale
    return {
        "mu_dynamic": mu_d,
        "delta_mu": dmu,
        "mu_dynamic_bias": mu_d / mu_dynamic - 1.0,
        "delta_mu_bias": dmu / (mu_static - mu_dynamic) - 1.0,
        **cyc,
    }


# ---------------------------------------------------------------------------------------------
# identification


@dataclass(frozen=True)
class CoulombIdentification:
    """Friction coefficients read off a measured stick-slip cycle (Eq. 4.1).

    Attributes
    ----------
    method : str
        ``"eq4.1"`` or ``"slip-arc"`` (module docstring).
    mu_dynamic : float
        Kinetic coefficient ``mu_d`` (mean over the cycles).
    delta_mu : float
        ``mu_s - mu_d``.
    mu_dynamic_spread, delta_mu_spread : float
        Standard deviations of the per-cycle values (NaN for one cycle).
    n_cycles : int
        Complete cycles used.
    entry_time, exit_time : numpy.ndarray
        Where each used stick phase begins and ends on the fitted arcs [s].
    entry_angle, exit_angle : numpy.ndarray
        ``dtheta_1`` and ``dtheta_2`` of each used stick phase [rad].
    stick_rate : numpy.ndarray
        Torsion rate ``beta`` while sticking, per phase [rad/s].
    mu_dynamic_cycles, delta_mu_cycles : numpy.ndarray
        Per-cycle values.
    arc_centre : numpy.ndarray
        Fitted centres ``c`` of the slip arcs [rad].
    slip_frequency : float
        Fitted damped frequency of the slip arcs ``omega_d / 2 pi`` [Hz].
    slip_decay : float
        Fitted decay rate ``delta`` [1/s].
    normal_force : float
        ``N`` [N] (mean over the cycles).
    stiffness, radius, damping : float
        ``k_theta`` [N m/rad], ``r`` [m], ``d_theta`` [N m s/rad] of the model.
    speed : float
        Mean motor speed [rad/s].
    segmentation : Segmentation
        The stick/slip phases the fit started from.
    record : xarray.Dataset or None
        The measurement it was identified from (what :meth:`plot` draws).
    """

    method: str
    mu_dynamic: float
    delta_mu: float
    mu_dynamic_spread: float
    delta_mu_spread: float
    n_cycles: int
    entry_time: np.ndarray = field(repr=False)
    exit_time: np.ndarray = field(repr=False)
    entry_angle: np.ndarray = field(repr=False)
    exit_angle: np.ndarray = field(repr=False)
    stick_rate: np.ndarray = field(repr=False)
    mu_dynamic_cycles: np.ndarray = field(repr=False)
    delta_mu_cycles: np.ndarray = field(repr=False)
    arc_centre: np.ndarray = field(repr=False)
    slip_frequency: float
    slip_decay: float
    normal_force: float
    stiffness: float
    radius: float
    damping: float
    speed: float
    segmentation: Segmentation = field(repr=False)
    record: xr.Dataset | None = field(default=None, repr=False, compare=False)

    @property
    def mu_static(self) -> float:
        """``mu_s = mu_d + (mu_s - mu_d)``."""
        return self.mu_dynamic + self.delta_mu

    @property
    def symmetry_axis(self) -> float:
        """``mu_d N r / k_theta`` [rad]: the centre of the slip arcs (Fig. 4.1)."""
        return self.mu_dynamic * self.normal_force * self.radius / self.stiffness

    def summary(self) -> str:
        """The short report (:meth:`lines`)."""
        return "\n".join(self.lines())

    def plot(self, record: xr.Dataset | None = None):
        """Fig. 4.1: the phase portrait with the stick entries and exits of ``record`` (the
        Dataset it was identified from; default :attr:`record`)."""
        from creepgroan.plot.measurements import plot_coulomb_identification

        record = self.record if record is None else record
        if record is None:
            raise ParameterError("record", "give the record the identification was read from")
        return plot_coulomb_identification(record, self)

    def lines(self) -> list[str]:
        """A short report."""

        def pm(x, s):
            return f"{x:.5g}" + ("" if not math.isfinite(s) else f" +- {s:.2g}")

        return [
            f"Coulomb identification ({self.method}, Eq. 4.1) over {self.n_cycles} cycles, "
            f"N = {self.normal_force:.5g} N, Omega0 = {self.speed:.4g} rad/s",
            f"mu_d = {pm(self.mu_dynamic, self.mu_dynamic_spread)}",
            f"mu_s - mu_d = {pm(self.delta_mu, self.delta_mu_spread)}",
            f"mu_s = {self.mu_static:.5g}",
            f"stick entry dtheta_1 = {np.mean(self.entry_angle):.6g} rad, "
            f"exit dtheta_2 = {np.mean(self.exit_angle):.6g} rad; slip arcs "
            f"{self.slip_frequency:.4g} Hz, decay {self.slip_decay:.4g} 1/s",
        ]

    def friction(self):
        """The identified law as :class:`creepgroan.friction.coulomb.Coulomb`."""

        return Coulomb(mu_static=self.mu_static, mu_dynamic=self.mu_dynamic)

    def to_dataset(self) -> xr.Dataset:
        """Per-cycle values on dim ``cycle`` plus the estimates as scalars (with units)."""
        cyc = {
            "entry_time": (self.entry_time, "s", "stick entry on the fitted arc"),
            "exit_time": (self.exit_time, "s", "stick exit on the fitted arc"),
            "entry_angle": (self.entry_angle, "rad", "dtheta_1: torsion at stick entry"),
            "exit_angle": (self.exit_angle, "rad", "dtheta_2: torsion at stick exit"),
            "stick_rate": (self.stick_rate, "rad/s", "torsion rate while sticking"),
            "mu_dynamic_cycle": (self.mu_dynamic_cycles, "1", "mu_d per cycle"),
            "delta_mu_cycle": (self.delta_mu_cycles, "1", "mu_s - mu_d per cycle"),
        }
        data = {k: ("cycle", v, {"units": u, "long_name": n}) for k, (v, u, n) in cyc.items()}
        data["arc_centre"] = (
            "arc",
            self.arc_centre,
            {"units": "rad", "long_name": "centre of the slip arc"},
        )
        for name, value, unit in (
            ("mu_dynamic", self.mu_dynamic, "1"),
            ("delta_mu", self.delta_mu, "1"),
            ("mu_static", self.mu_static, "1"),
            ("mu_dynamic_spread", self.mu_dynamic_spread, "1"),
            ("delta_mu_spread", self.delta_mu_spread, "1"),
            ("slip_frequency", self.slip_frequency, "Hz"),
            ("slip_decay", self.slip_decay, "1/s"),
            ("normal_force", self.normal_force, "N"),
        ):
            data[name] = ((), float(value), {"units": unit})
        return xr.Dataset(
            data,
            attrs={
                "method": self.method,
                "n_cycles": self.n_cycles,
                "shaft.stiffness": self.stiffness,
                "shaft.radius": self.radius,
                "shaft.damping": self.damping,
                "speed": self.speed,
            },
        )


def _normal_force(ds: xr.Dataset, model: BrakeModel, normal_force, pressure_area):
    """Normal force per sample [N]: given, the channel, pressure x area, or the model's."""
    n = ds.sizes["time"]
    if normal_force is not None:
        return np.full(n, float(normal_force))
    if "normal_force" in ds:
        return np.asarray(ds["normal_force"].values, dtype=float)
    area = pressure_area if pressure_area is not None else model.pressure_area
    if "pressure" in ds:
        if area is None:
            raise ParameterError(
                "brake.pressure_area", "the pressure channel needs the model's pressure area"
            )
        return np.asarray(ds["pressure"].values, dtype=float) * BAR * float(area)
    t = np.asarray(ds["time"].values, dtype=float)
    return np.asarray(model.normal_force_schedule()(t), dtype=float)


def _arc_basis(tau: np.ndarray, wd: float, delta: float) -> np.ndarray:
    e = np.exp(-delta * tau)
    return np.column_stack([np.ones_like(tau), e * np.cos(wd * tau), e * np.sin(wd * tau)])


def _fit_arcs(arcs, wd0: float, delta0: float):
    """Common (omega_d, delta) by variable projection; per arc (c, A, B)."""

    def residuals(p):
        wd, delta = p
        out = []
        for tau, y in arcs:
            a = _arc_basis(tau, wd, delta)
            coef, *_ = np.linalg.lstsq(a, y, rcond=None)
            out.append(y - a @ coef)
        return np.concatenate(out)

    scale = np.array([wd0, max(abs(delta0), 0.02 * wd0)])
    res = scipy.optimize.least_squares(
        lambda q: residuals(q * scale),
        np.array([1.0, delta0 / scale[1]]),
        x_scale=1.0,
        xtol=1e-12,
        ftol=1e-12,
        gtol=1e-12,
    )
    wd, delta = res.x * scale
    coefs = []
    for tau, y in arcs:
        a = _arc_basis(tau, wd, delta)
        coef, *_ = np.linalg.lstsq(a, y, rcond=None)
        coefs.append(coef)
    return float(wd), float(delta), coefs


def _arc_rate(coef, wd: float, delta: float, tau):
    _, a, b = coef
    e = np.exp(-delta * tau)
    cs, sn = np.cos(wd * tau), np.sin(wd * tau)
    return e * ((-delta * a + wd * b) * cs + (-delta * b - wd * a) * sn)


def _arc_angle(coef, wd: float, delta: float, tau):
    c, a, b = coef
    e = np.exp(-delta * tau)
    return c + e * (a * np.cos(wd * tau) + b * np.sin(wd * tau))


def _meet(coef, wd, delta, level: float, tau0: float, half: float) -> float:
    """The time (on the arc's own axis) nearest ``tau0`` where the arc's rate is ``level``."""
    grid = np.linspace(tau0 - half, tau0 + half, 801)
    g = _arc_rate(coef, wd, delta, grid) - level
    roots = np.flatnonzero(np.sign(g[:-1]) != np.sign(g[1:]))
    if roots.size == 0:
        return float(grid[int(np.argmin(np.abs(g)))])
    cands = []
    for i in roots:
        r = scipy.optimize.brentq(
            lambda s: float(_arc_rate(coef, wd, delta, s)) - level, grid[i], grid[i + 1]
        )
        cands.append(r)
    cands = np.asarray(cands)
    return float(cands[int(np.argmin(np.abs(cands - tau0)))])


def _before(t: np.ndarray, x: np.ndarray, t0: float, fs: float) -> float:
    """``x`` just before ``t0``: a straight line through ``[t0 - 0.5 ms, t0 - 0.1 ms]``."""
    a = int(np.searchsorted(t, t0 - 5e-4))
    b = int(np.searchsorted(t, t0 - 1e-4))
    if b - a < 3:
        i = max(min(int(np.searchsorted(t, t0)) - 1, t.size - 1), 0)
        return float(x[i])
    _, icpt = np.polyfit(t[a:b] - t0, x[a:b], 1)
    return float(icpt)


def identify_coulomb(
    ds: xr.Dataset,
    model: BrakeModel,
    *,
    method: str = "eq4.1",
    normal_force: float | None = None,
    pressure_area: float | None = None,
    speed: float | None = None,
    segmentation: Segmentation | None = None,
    transient: float = 0.0,
) -> CoulombIdentification:
    """``mu_d`` and ``mu_s - mu_d`` from a measured stick-slip record (Eq. 4.1).

    Parameters
    ----------
    ds : xarray.Dataset
        A measurement (or simulation) on ``time`` with ``torsion_angle`` [rad], ``speed``
        (or ``speed=``) and the load: ``normal_force`` [N] or ``pressure`` [bar] (or
        ``normal_force=``, else the model's operating load).
    model : BrakeModel
        The known structure: ``shaft.stiffness``, ``shaft.radius`` (Eq. 4.1),
        ``shaft.inertia`` and ``shaft.damping`` (starting values of the arc fit; the
        ``slip-arc`` estimate), ``pressure_area``.
    method : {"eq4.1", "slip-arc"}, default "eq4.1"
        Module docstring.
    normal_force : float, optional
        Constant ``N`` [N], overriding the channels.
    pressure_area : float, optional
        [m^2], overriding the model's.
    speed : float, optional
        Constant motor speed [rad/s] (for the segmentation).
    segmentation : Segmentation, optional
        Reuse one from :func:`creepgroan.signals.events.segment_stick_slip`.
    transient : float, default 0
        Ignore cycles whose stick phase begins before this time [s].

    Returns
    -------
    CoulombIdentification

    Raises
    ------
    ParameterError
        No torsion angle, fewer than one complete cycle, or an unknown method.
    """
    if method not in METHODS:
        raise ParameterError("method", f"unknown {method!r}; allowed: {', '.join(METHODS)}")
    source = str(ds.attrs.get("source", "dataset"))
    if "torsion_angle" not in ds:
        raise ParameterError(source, "no torsion_angle channel (Eq. 4.1 reads the torsion)")
    sh = model.structure.shaft
    seg = segmentation
    if seg is None:
        seg = segment_stick_slip(ds, speed=speed, radius=sh.radius)
    t = seg.time
    y = np.asarray(ds["torsion_angle"].values, dtype=float)
    fs = seg.sample_rate
    margin = max(round(ARC_MARGIN * fs), 1)
    ph = seg.phases
    complete = np.flatnonzero(seg.arrested & seg.released)

    def index(time: float) -> int:
        return int(np.searchsorted(t, time))

    # slip arcs between consecutive stick phases (release of j -> arrest of j + 1)
    arcs, arc_of = [], {}
    for j in range(ph.shape[0] - 1):
        if not (seg.released[j] and seg.arrested[j + 1]):
            continue
        a, b = index(ph[j, 1]) + margin, index(ph[j + 1, 0]) - margin
        if b - a < MIN_SAMPLES:
            continue
        arc_of[j] = len(arcs)
        arcs.append((t[a:b] - ph[j, 1], y[a:b], ph[j + 1, 0] - ph[j, 1]))
    if not arcs:
        raise ParameterError(source, "no complete slip arc between two stick phases")
    omega0 = math.sqrt(sh.stiffness / sh.inertia)
    delta0 = sh.damping / (2.0 * sh.inertia)
    wd0 = math.sqrt(max(omega0 * omega0 - delta0 * delta0, 0.25 * omega0 * omega0))
    wd, delta, coefs = _fit_arcs([(tau, yy) for tau, yy, _ in arcs], wd0, delta0)

    # stick lines, and where the neighbouring arcs meet them
    force = _normal_force(ds, model, normal_force, pressure_area)
    pad_acc = None
    if "pad_acceleration" in ds:
        pad_acc = np.asarray(ds["pad_acceleration"].values, dtype=float)
    rows = []
    half = 2.0 * ARC_MARGIN + 2.0 / fs
    for j in complete:
        if j - 1 not in arc_of or j not in arc_of or ph[j, 0] < transient:
            continue
        a, b = index(ph[j, 0]) + margin, index(ph[j, 1]) - margin
        if b - a >= MIN_SAMPLES:
            beta = float(np.polyfit(t[a:b] - ph[j, 0], y[a:b], 1)[0])
        else:
            beta = float(np.median(seg.torsion_rate[index(ph[j, 0]) : index(ph[j, 1]) + 1]))
        before, after = arc_of[j - 1], arc_of[j]
        t_before0 = ph[j - 1, 1]  # the arc before runs on tau = t - release of phase j - 1
        tau_in = _meet(coefs[before], wd, delta, beta, ph[j, 0] - t_before0, half)
        tau_out = _meet(coefs[after], wd, delta, beta, 0.0, half)
        entry = float(_arc_angle(coefs[before], wd, delta, tau_in))
        exit_ = float(_arc_angle(coefs[after], wd, delta, tau_out))
        i0, i1 = index(ph[j - 1, 1]), index(ph[j, 1]) + 1
        n_cycle = float(np.mean(force[i0:i1]))
        scale = sh.stiffness / (2.0 * n_cycle * sh.radius)
        if method == "eq4.1":
            mu_d = (exit_ + entry) * scale
            dmu = (exit_ - entry) * scale
        else:
            centre = 0.5 * (coefs[before][0] + coefs[after][0])
            mu_d = centre * sh.stiffness / (n_cycle * sh.radius)
            torque = sh.stiffness * exit_ + sh.damping * beta
            if pad_acc is not None:
                # disk and pads move together while sticking: r dtheta_dd = -xdd, so the
                # contact also carries the disk's inertia torque I dtheta_dd = -I xdd / r
                torque -= sh.inertia * _before(t, pad_acc, ph[j, 1] + tau_out, fs) / sh.radius
            mu_s = torque / (n_cycle * sh.radius)
            dmu = mu_s - mu_d
        rows.append(
            (t_before0 + tau_in, ph[j, 1] + tau_out, entry, exit_, beta, mu_d, dmu, n_cycle)
        )
    if not rows:
        raise ParameterError(
            source,
            "no complete stick-slip cycle (a stick phase with a slip arc on both sides); "
            "record more cycles",
        )
    r = np.asarray(rows, dtype=float)
    n = r.shape[0]

    def spread(x):
        return float(np.std(x, ddof=1)) if x.size > 1 else math.nan

    return CoulombIdentification(
        method=method,
        mu_dynamic=float(np.mean(r[:, 5])),
        delta_mu=float(np.mean(r[:, 6])),
        mu_dynamic_spread=spread(r[:, 5]),
        delta_mu_spread=spread(r[:, 6]),
        n_cycles=n,
        entry_time=r[:, 0],
        exit_time=r[:, 1],
        entry_angle=r[:, 2],
        exit_angle=r[:, 3],
        stick_rate=r[:, 4],
        mu_dynamic_cycles=r[:, 5],
        delta_mu_cycles=r[:, 6],
        arc_centre=np.array([c[0] for c in coefs]),
        slip_frequency=wd / (2.0 * math.pi),
        slip_decay=delta,
        normal_force=float(np.mean(r[:, 7])),
        stiffness=float(sh.stiffness),
        radius=float(sh.radius),
        damping=float(sh.damping),
        speed=float(np.mean(seg.speed)),
        segmentation=seg,
        record=ds,
    )
