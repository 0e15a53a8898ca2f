"""Proportional-integral observer of the friction force (thesis 4.3, Eq. 4.4-4.7).

The disk-shaft subsystem with the friction force ``F_R`` as its input (Eq. 4.4)::

    d/dt [dtheta, dtheta_dot] = A [dtheta, dtheta_dot] + B F_R,
    A = [[0, 1], [-k_theta/I, -d_theta/I]],   B = [0, r/I]^T.

Treating ``F_R`` as an unknown, slowly varying state (``dF_R/dt = 0``) gives
the augmented system ``xi = [dtheta, dtheta_dot, F_R]``::

    d(xi)/dt = A_a xi,   A_a = [[A, B], [0, 0]],   y = C xi,

with the measured outputs ``y``: the thesis measures both the angle (strain
gauges) and its rate, ``C = [I_2, 0]``. The observer of Eq. 4.5-4.6 is

    d(xi_hat)/dt = A_a xi_hat + L (y - C xi_hat) = (A_a - L C) xi_hat + L y,
    L = [L1; L2],

and its error ``e = xi - xi_hat`` obeys Eq. 4.7, ``de/dt = (A_a - L C) e``
(for a constant ``F_R``): the observer converges iff every eigenvalue of
``A_a - L C`` has a negative real part, which gains can enforce iff
``(A_a, C)`` is observable.

Observability (rank of ``[C; C A_a; C A_a^2]``): angle and rate, 3; the angle
alone, 3; the rate alone, 2: a constant force offset and a constant torsion
offset (``r dF = k_theta d(dtheta)``) leave the rate unchanged, so a rate
signal alone cannot observe the friction force.

The gains come from pole placement (:func:`scipy.signal.place_poles` on the
dual pair ``(A_a^T, C^T)``) or are the thesis' ``L1 = diag(1e3, 1e3)`` [1/s],
``L2 = [1e7, 1e7]`` [N/(rad s), N s/rad... as printed: N/s, N]. The
continuous observer is discretised at the record's sample interval ``T``:

* ``"zoh"`` (default): zero-order hold, exact for measurements held constant
  over each interval: ``xi_{k+1} = Phi xi_k + Gamma y_k`` with ``Phi =
  exp(F T)`` and ``Gamma = int_0^T exp(F s) ds L`` from one matrix
  exponential of the block matrix ``[[F, L], [0, 0]] T`` (``F = A_a - L C``);
* ``"foh"``: first-order (triangle) hold, exact for measurements linear
  between samples (``[[F, L, 0], [0, 0, I/T], [0, 0, 0]] T``);
* ``"bilinear"``: the trapezoidal rule (Tustin).

The stick/slip segmentation of the observed record (Fig. 4.17) applies the
simulator's definition of stick (``|v| < stick_tolerance r |Omega0|``,
``docs/dataset-schema.md``) to an estimate of the sliding velocity
``v_hat = r (Omega0 - dtheta_dot_hat) - xdot_hat``: the disk's part from the
observer's rate, the pad's part from the observed force filtered through the
structure's (linear, friction-free) pad dynamics (:func:`pad_velocity`; zero
for the one-dof model). The default tolerance, 10 % of ``r Omega0``, sits
above the estimate's error with 1 % measurement noise (a few per cent, mostly
the pad's ringing after the force drop at slip-to-stick, which a causal
observer of bounded bandwidth follows late).

:func:`compare_friction` sets the observed force against the friction force
of each model simulated from the record's initial state (Table 4.4). The segmentation and
the statistics live in :mod:`creepgroan.identify.stick_phases` (re-exported here).

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.signal
import xarray as xr

from creepgroan.errors import ParameterError
from creepgroan.identify.bristle import Record, prepare_record, simulate_from_record
from creepgroan.identify.stick_phases import friction_statistics, pad_velocity, stick_segmentation
from creepgroan.models import BrakeModel, Shaft

__all__ = [
    "DISCRETIZATIONS",
    "OUTPUTS",
    "THESIS_L1",
    "THESIS_L2",
    "FrictionObserver",
    "augmented_system",
    "compare_friction",
    "default_poles",
    "friction_statistics",
    "observability_matrix",
    "observe",
    "pad_velocity",
    "stick_segmentation",
]

#: Measured outputs: name -> rows of ``C`` over ``[dtheta, dtheta_dot, F_R]``.
OUTPUTS: dict[str, tuple[tuple[float, float, float], ...]] = {
    "angle+rate": ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
    "angle": ((1.0, 0.0, 0.0),),
    "rate": ((0.0, 1.0, 0.0),),
}

#: Discretisations of the continuous observer.
DISCRETIZATIONS = ("zoh", "foh", "bilinear")

#: The thesis' gains (section 4.3): ``L1 = diag(1e3, 1e3)`` [1/s] ...
THESIS_L1 = np.diag([1.0e3, 1.0e3])
#: ... and ``L2 = [1e7, 1e7]`` (N/(rad s) on the angle, N/rad on the rate).
THESIS_L2 = np.array([[1.0e7, 1.0e7]])


def augmented_system(shaft: Shaft) -> tuple[np.ndarray, np.ndarray]:
    """``(A_a, B)``: the augmented matrix of Eq. 4.5 and the force input of Eq. 4.4.

    Parameters
    ----------
    shaft : Shaft
        ``I`` [kg m^2], ``k_theta`` [N m/rad], ``d_theta`` [N m s/rad], ``r`` [m].

    Returns
    -------
    a_aug : ndarray (3, 3)
        ``[[0, 1, 0], [-k/I, -d/I, r/I], [0, 0, 0]]``.
    b : ndarray (2,)
        ``[0, r/I]``.
    """
    i, k, d, r = shaft.inertia, shaft.stiffness, shaft.damping, shaft.radius
    a = np.array([[0.0, 1.0, 0.0], [-k / i, -d / i, r / i], [0.0, 0.0, 0.0]])
    return a, np.array([0.0, r / i])


def _output_matrix(outputs: str) -> np.ndarray:
    if outputs not in OUTPUTS:
        raise ParameterError("outputs", f"unknown {outputs!r}; allowed: {', '.join(OUTPUTS)}")
    return np.array(OUTPUTS[outputs], dtype=float)


def observability_matrix(a: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``[C; C A; ...; C A^(n-1)]`` of the pair ``(A, C)``."""
    a = np.asarray(a, dtype=float)
    c = np.atleast_2d(np.asarray(c, dtype=float))
    blocks = [c]
    for _ in range(a.shape[0] - 1):
        blocks.append(blocks[-1] @ a)
    return np.vstack(blocks)


def _rank(shaft: Shaft, c: np.ndarray) -> int:
    a, _ = augmented_system(shaft)
    # Scale the states to the same order (rad, rad/s, N) so the rank test is not fooled.
    w0 = shaft.natural_frequency
    f_scale = shaft.stiffness / shaft.radius
    s = np.diag([1.0, w0, f_scale])
    sinv = np.diag(1.0 / np.diag(s))
    o = observability_matrix(sinv @ a @ s, c @ s / np.abs(c @ s).max(axis=1, keepdims=True))
    return int(np.linalg.matrix_rank(o, tol=1e-9 * np.abs(o).max()))


def default_poles(shaft: Shaft, bandwidth: float = 3000.0) -> np.ndarray:
    """Default observer poles: three real poles at ``-bandwidth * (1, 1.25, 1.5)`` [rad/s].

    The default bandwidth, 3000 rad/s (480 Hz), is about 13 times the shaft's
    natural frequency of the idealized rig (226 rad/s) and above the pad
    carrier mode (about 200 Hz) that shapes the friction force around the
    stick/slip transitions; the measurement noise in the estimate grows with
    it (docs/identification.md has the trade-off).

    Parameters
    ----------
    shaft : Shaft
    bandwidth : float
        [rad/s], > 0.
    """
    if not bandwidth > 0 or not math.isfinite(bandwidth):
        raise ParameterError("bandwidth", f"must be > 0 rad/s, got {bandwidth}")
    return -float(bandwidth) * np.array([1.0, 1.25, 1.5])


@dataclass(frozen=True)
class FrictionObserver:
    """The PI observer of Eq. 4.5-4.7 for one shaft and one set of gains.

    Parameters
    ----------
    shaft : Shaft
    gain : ndarray (3, p)
        ``L = [L1; L2]``: ``L1`` (2, p) on ``[dtheta, dtheta_dot]``, ``L2`` (1, p) on ``F_R``.
    outputs : {"angle+rate", "angle"}
        The measured outputs (``p`` = 2 or 1).
    """

    shaft: Shaft
    gain: np.ndarray
    outputs: str = "angle+rate"

    def __post_init__(self) -> None:
        c = _output_matrix(self.outputs)
        gain = np.asarray(self.gain, dtype=float)
        if gain.ndim == 1:
            gain = gain.reshape(3, -1)
        if gain.shape != (3, c.shape[0]):
            raise ParameterError(
                "gain",
                f"needs shape (3, {c.shape[0]}) for outputs {self.outputs!r}, got {gain.shape}",
            )
        if not np.all(np.isfinite(gain)):
            raise ParameterError("gain", "must be finite")
        rank = _rank(self.shaft, c)
        if rank < 3:
            raise ParameterError(
                "outputs",
                f"{self.outputs!r} leaves the friction force unobservable (observability rank "
                f"{rank} < 3): the rate alone cannot tell a force offset from a torsion offset; "
                "measure the angle",
            )
        object.__setattr__(self, "gain", gain)
        poles = self.poles
        if not np.all(poles.real < 0):
            raise ParameterError(
                "gain",
                f"the observer error dynamics (Eq. 4.7) are unstable: eigenvalues {poles}",
            )

    @classmethod
    def thesis(cls, shaft: Shaft) -> FrictionObserver:
        """The gains of section 4.3: ``L1 = diag(1e3, 1e3)``, ``L2 = [1e7, 1e7]``."""
        return cls(shaft, np.vstack([THESIS_L1, THESIS_L2]), "angle+rate")

    @classmethod
    def place(
        cls,
        shaft: Shaft,
        poles: Sequence[float | complex] | None = None,
        outputs: str = "angle+rate",
    ) -> FrictionObserver:
        """Gains that put the eigenvalues of ``A_a - L C`` at ``poles`` [rad/s].

        Parameters
        ----------
        shaft : Shaft
        poles : sequence of 3 numbers, optional
            In the open left half plane (complex ones in conjugate pairs; a
            value at most ``p`` times); default :func:`default_poles`.
        outputs : {"angle+rate", "angle"}
        """
        c = _output_matrix(outputs)
        p = default_poles(shaft) if poles is None else np.asarray(poles, dtype=complex)
        if p.shape != (3,):
            raise ParameterError("poles", f"needs 3 poles (2 shaft states + F_R), got {p.size}")
        if not np.all(np.isfinite(p)) or not np.all(p.real < 0):
            raise ParameterError("poles", f"must lie in the open left half plane, got {p}")
        if np.all(p.imag == 0):
            p = p.real
        rank = _rank(shaft, c)
        if rank < 3:
            raise ParameterError(
                "outputs",
                f"{outputs!r} leaves the friction force unobservable (observability rank "
                f"{rank} < 3): measure the angle",
            )
        a, _ = augmented_system(shaft)
        try:
            placed = scipy.signal.place_poles(a.T, c.T, p)
        except ValueError as exc:
            raise ParameterError("poles", str(exc)) from None
        return cls(shaft, np.asarray(placed.gain_matrix, dtype=float).T, outputs)

    @property
    def output_matrix(self) -> np.ndarray:
        """``C`` (p, 3)."""
        return _output_matrix(self.outputs)

    @property
    def error_matrix(self) -> np.ndarray:
        """``A_a - L C`` of Eq. 4.6-4.7."""
        a, _ = augmented_system(self.shaft)
        return a - self.gain @ self.output_matrix

    @property
    def poles(self) -> np.ndarray:
        """Eigenvalues of the error dynamics [rad/s]."""
        return np.linalg.eigvals(self.error_matrix)

    @property
    def settling_time(self) -> float:
        """``ln(1e4) / min |Re(pole)|`` [s]: an initial error decays 1e4-fold."""
        return float(math.log(1e4) / np.min(np.abs(self.poles.real)))

    def ramp_lag(self, force_rate: float) -> np.ndarray:
        """Steady error ``xi - xi_hat`` under a force ramp ``dF_R/dt`` [N/s] (closed form).

        With ``dF_R/dt = c`` the augmented state obeys ``d(xi)/dt = A_a xi + e3 c``
        and the error ``de/dt = (A_a - L C) e + e3 c``, so ``e -> -(A_a - L C)^-1 e3 c``.
        """
        return -np.linalg.solve(self.error_matrix, np.array([0.0, 0.0, float(force_rate)]))

    def discretize(self, dt: float, method: str = "zoh") -> tuple[np.ndarray, ...]:
        """The observer's recursion at sample interval ``dt`` [s].

        Returns
        -------
        tuple
            ``"zoh"``: ``(Phi, Gamma)``, ``xi_{k+1} = Phi xi_k + Gamma y_k``;
            ``"foh"``: ``(Phi, Gamma1, Gamma2)``, ``+ Gamma1 y_k + Gamma2 (y_{k+1} - y_k)``;
            ``"bilinear"``: ``(Phi, Gamma)``, ``+ Gamma (y_k + y_{k+1})``.
        """
        if not dt > 0 or not math.isfinite(dt):
            raise ParameterError("sample interval", f"must be > 0 s, got {dt}")
        f = self.error_matrix
        lg = self.gain
        n, p = lg.shape
        if method == "zoh":
            m = np.zeros((n + p, n + p))
            m[:n, :n], m[:n, n:] = f, lg
            e = scipy.linalg.expm(m * dt)
            return e[:n, :n], e[:n, n:]
        if method == "foh":
            m = np.zeros((n + 2 * p, n + 2 * p))
            m[:n, :n], m[:n, n : n + p] = f, lg
            m[n : n + p, n + p :] = np.eye(p) / dt
            e = scipy.linalg.expm(m * dt)
            return e[:n, :n], e[:n, n : n + p], e[:n, n + p :]
        if method == "bilinear":
            left = np.eye(n) - f * dt / 2.0
            phi = np.linalg.solve(left, np.eye(n) + f * dt / 2.0)
            gam = np.linalg.solve(left, lg * dt / 2.0)
            return phi, gam
        raise ParameterError(
            "discretization", f"unknown {method!r}; allowed: {', '.join(DISCRETIZATIONS)}"
        )

    def run(
        self,
        time: np.ndarray,
        angle: np.ndarray,
        rate: np.ndarray | None = None,
        *,
        method: str = "zoh",
        initial: np.ndarray | None = None,
    ) -> np.ndarray:
        """Run the discretised observer over uniformly sampled measurements.

        Parameters
        ----------
        time : ndarray (n,)
            Uniform sample times [s].
        angle : ndarray (n,)
            Measured ``dtheta`` [rad].
        rate : ndarray (n,), optional
            Measured ``dtheta_dot`` [rad/s] (needed for ``"angle+rate"``).
        method : {"zoh", "foh", "bilinear"}
        initial : ndarray (3,), optional
            ``xi_hat`` at the first sample; default the first measurements
            and the static force ``k_theta dtheta_0 / r``.

        Returns
        -------
        ndarray (n, 3)
            ``[dtheta_hat, dtheta_dot_hat, F_R_hat]`` per sample.
        """
        t = np.asarray(time, dtype=float)
        if t.ndim != 1 or t.size < 2:
            raise ParameterError("time", "needs >= 2 samples")
        dt = np.diff(t)
        step = float(np.mean(dt))
        if np.any(np.abs(dt - step) > 1e-6 * step):
            raise ParameterError(
                "time", "the observer needs uniform sampling (resample the record first)"
            )
        y = np.asarray(angle, dtype=float)[:, None]
        if self.outputs == "angle+rate":
            if rate is None:
                raise ParameterError("rate", "outputs 'angle+rate' need the measured rate")
            y = np.column_stack([angle, rate]).astype(float)
        if y.shape[0] != t.size or not np.all(np.isfinite(y)):
            raise ParameterError("measurements", "need one finite value per sample")
        s = self.shaft
        if initial is None:
            r0 = float(rate[0]) if rate is not None else 0.0
            initial = np.array(
                [float(angle[0]), r0, (s.stiffness * float(angle[0]) + s.damping * r0) / s.radius]
            )
        xi = np.asarray(initial, dtype=float).copy()
        mats = self.discretize(step, method)
        phi = mats[0]
        if method == "zoh":
            drive = y @ mats[1].T
        elif method == "foh":
            dy = np.vstack([np.diff(y, axis=0), np.zeros((1, y.shape[1]))])
            drive = y @ mats[1].T + dy @ mats[2].T
        else:
            ysum = np.vstack([y[:-1] + y[1:], 2.0 * y[-1:]])
            drive = ysum @ mats[1].T
        out = np.empty((t.size, 3))
        out[0] = xi
        p00, p01, p02 = phi[0]
        p10, p11, p12 = phi[1]
        p20, p21, p22 = phi[2]
        a, b, c = xi
        for k in range(t.size - 1):
            g = drive[k]
            a, b, c = (
                p00 * a + p01 * b + p02 * c + g[0],
                p10 * a + p11 * b + p12 * c + g[1],
                p20 * a + p21 * b + p22 * c + g[2],
            )
            out[k + 1, 0] = a
            out[k + 1, 1] = b
            out[k + 1, 2] = c
        return out


def _make_observer(shaft: Shaft, poles, gains: str, outputs: str) -> FrictionObserver:
    if gains == "thesis":
        if poles is not None:
            raise ParameterError("poles", "give poles or the thesis' gains, not both")
        if outputs != "angle+rate":
            raise ParameterError("outputs", "the thesis' gains use angle and rate")
        return FrictionObserver.thesis(shaft)
    if gains != "place":
        raise ParameterError("gains", f"unknown {gains!r}; allowed: place, thesis")
    return FrictionObserver.place(shaft, poles, outputs)


def observe(
    data: xr.Dataset | Record,
    model: BrakeModel,
    *,
    poles: Sequence[float | complex] | None = None,
    gains: str = "place",
    outputs: str = "angle+rate",
    discretization: str = "zoh",
    window: tuple[float, float] | str | None = None,
    stick_tolerance: float = 0.1,
    min_run: float = 2e-4,
) -> xr.Dataset:
    """Observe the friction force of a measured record (thesis 4.3, Fig. 4.17).

    Parameters
    ----------
    data : xarray.Dataset or Record
        ``time``, ``torsion_angle``, ``torsion_rate`` (and ``speed``; see
        :func:`~creepgroan.identify.bristle.prepare_record`).
    model : BrakeModel
        Its shaft (``I``, ``k_theta``, ``d_theta``, ``r``) is the observer's
        model; the friction law is not used.
    poles : sequence of 3, optional
        Observer poles [rad/s] (default :func:`default_poles`).
    gains : {"place", "thesis"}
        Pole placement, or the thesis' ``L1``/``L2``.
    outputs : {"angle+rate", "angle"}
    discretization : {"zoh", "foh", "bilinear"}
    window : (t0, t1) or "T0:T1", optional
    stick_tolerance, min_run : float
        See :func:`stick_segmentation`.

    Returns
    -------
    xarray.Dataset
        On ``time``: ``friction_force`` (observed ``F_R_hat``, N),
        ``torsion_angle``/``torsion_rate`` (the observer's estimates),
        ``stick`` (bool), ``converged`` (bool: after the settling time).
        Attributes: ``poles_real``/``poles_imag`` [rad/s], ``gain`` (flattened
        ``L``), ``discretization``, ``settling_time`` [s], ``speed`` [rad/s],
        ``normal_force`` [N], ``sample_rate`` [Hz].
    """
    record = data if isinstance(data, Record) else prepare_record(data, model, window=window)
    observer = _make_observer(model.structure.shaft, poles, gains, outputs)
    est = observer.run(record.time, record.angle, record.rate, method=discretization)
    fs = record.sample_rate
    mech = model.structure.mechanics()
    r = mech.radius
    xdot = pad_velocity(mech, est[:, 2], fs)
    v_hat = r * (record.speed - est[:, 1]) - xdot
    stick = stick_segmentation(
        v_hat, r * record.speed, fs, stick_tolerance=stick_tolerance, min_run=min_run
    )
    converged = record.time >= record.time[0] + observer.settling_time
    poles_ = observer.poles
    ds = xr.Dataset(
        {
            "friction_force": (
                "time",
                est[:, 2],
                {"units": "N", "long_name": "observed friction force F_R"},
            ),
            "torsion_angle": (
                "time",
                est[:, 0],
                {"units": "rad", "long_name": "observed torsion angle"},
            ),
            "torsion_rate": (
                "time",
                est[:, 1],
                {"units": "rad/s", "long_name": "observed torsion rate"},
            ),
            "relative_velocity": (
                "time",
                v_hat,
                {"units": "m/s", "long_name": "estimated sliding velocity"},
            ),
            "measured_torsion_angle": ("time", record.angle, {"units": "rad"}),
            "measured_torsion_rate": ("time", record.rate, {"units": "rad/s"}),
        },
        coords={"time": ("time", record.time, {"units": "s", "long_name": "time"})},
    )
    ds["stick"] = ("time", stick, {"long_name": "contact sticks (observer)"})
    ds["converged"] = ("time", converged, {"long_name": "after the observer's settling time"})
    order = np.argsort(-poles_.real)
    ds.attrs.update(
        {
            "poles_real": poles_.real[order],
            "poles_imag": poles_.imag[order],
            "gain": observer.gain.ravel(),
            "outputs": outputs,
            "gains": gains,
            "discretization": discretization,
            "settling_time": observer.settling_time,
            "speed": record.speed,
            "normal_force": record.normal_force,
            "sample_rate": fs,
            "stick_tolerance": float(stick_tolerance),
            "model_name": model.name,
        }
    )
    return ds


def compare_friction(
    observed: xr.Dataset,
    models: Mapping[str, BrakeModel] | Sequence[BrakeModel],
    record: Record | xr.Dataset,
    *,
    rtol: float = 1e-8,
) -> xr.Dataset:
    """Table 4.4: each model's friction force against the observed one.

    Every model is simulated over the record's times from the record's
    initial state (Eq. 4.3, :func:`~creepgroan.identify.bristle.simulate_from_record`),
    so its stick-slip cycles run in step with the measured ones.

    Parameters
    ----------
    observed : xarray.Dataset
        The output of :func:`observe`.
    models : mapping name -> BrakeModel, or sequence of BrakeModel
    record : Record or xarray.Dataset
        The measured record the observer ran on.
    rtol : float

    Returns
    -------
    xarray.Dataset
        Dimension ``source`` (``"observed"`` then the models): ``slip_mean``,
        ``stick_max``, ``stick_min`` [N] (see :func:`friction_statistics`; a model's
        stick phases with the observer's ``stick_tolerance`` on its sliding velocity),
        ``rms_difference`` [N] (model minus observed over the converged
        samples; 0 for the observed), ``relative_rms_difference`` (over the
        RMS of the observed force); and ``friction_force`` on (``source``,
        ``time``).
    """
    if isinstance(models, Mapping):
        items = list(models.items())
    else:
        items = [(m.name or f"model {i + 1}", m) for i, m in enumerate(models)]
    if not items:
        raise ParameterError("models", "give at least one model to compare with")
    if not isinstance(record, Record):
        model0 = items[0][1]
        record = prepare_record(record, model0)
    t_obs = observed["time"].values
    if t_obs.size != record.n_samples or not np.allclose(t_obs, record.time):
        raise ParameterError("observed", "does not lie on the record's time axis")
    valid = np.asarray(observed["converged"].values, dtype=bool)
    tol = float(observed.attrs.get("stick_tolerance", 0.1))
    stick_obs = np.asarray(observed["stick"].values, dtype=bool)
    f_obs = np.asarray(observed["friction_force"].values, dtype=float)
    names = ["observed"]
    forces = [f_obs]
    stats = [friction_statistics(f_obs, stick_obs, valid)]
    rms = [0.0]
    ref = float(np.sqrt(np.mean(f_obs[valid] ** 2))) if valid.any() else math.nan
    for name, model in items:
        sim = simulate_from_record(model, record, rtol=rtol)
        f = np.asarray(sim["friction_force"].values)
        v = np.asarray(sim["relative_velocity"].values)
        stick = np.abs(v) < tol * abs(record.speed) * model.structure.shaft.radius
        names.append(str(name))
        forces.append(f)
        stats.append(friction_statistics(f, stick, valid))
        rms.append(
            float(np.sqrt(np.mean((f[valid] - f_obs[valid]) ** 2))) if valid.any() else math.nan
        )
    ds = xr.Dataset(
        {
            key: ("source", np.array([s[key] for s in stats]), {"units": "N"})
            for key in ("slip_mean", "stick_max", "stick_min")
        },
        coords={"source": ("source", np.array(names, dtype=object))},
    )
    ds["rms_difference"] = ("source", np.array(rms), {"units": "N"})
    ds["relative_rms_difference"] = ("source", np.array(rms) / ref, {"units": "1"})
    ds["friction_force"] = (("source", "time"), np.vstack(forces), {"units": "N"})
    ds = ds.assign_coords(time=("time", record.time, {"units": "s"}))
    return ds
