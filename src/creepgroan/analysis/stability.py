"""Steady sliding and its stability: equilibrium, Jacobian eigenvalues, Hopf points.

The equilibrium of every smooth model is steady sliding at ``v = r Omega0``
(thesis Eq. 3.44, 5.25); its stability follows from the eigenvalues of the
Jacobian there (Eq. 3.25, 3.45). The Jacobian is the analytic one of the
compiled kernel (errata 8: never a transcription of the printed
matrices; it is tested against finite differences). The II/III boundary of
the map of creep groan is where the largest real part crosses zero.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr
from scipy.optimize import brentq

from creepgroan.errors import ParameterError
from creepgroan.models import BAR, BrakeModel, Schedule
from creepgroan.simulation import compile_model, initial_state
from creepgroan.solvers.smooth import CompiledSystem


@dataclass(frozen=True)
class Stability:
    """Stability of steady sliding at one operating point.

    Attributes
    ----------
    speed : float
        Motor speed [rad/s].
    normal_force : float
        [N].
    equilibrium : ndarray
        The steady-sliding state.
    state_names : tuple of str
    eigenvalues : ndarray (complex)
        Of the Jacobian at the equilibrium, sorted by decreasing real part [1/s].
    """

    speed: float
    normal_force: float
    equilibrium: np.ndarray
    state_names: tuple[str, ...]
    eigenvalues: np.ndarray

    @property
    def max_real_eigenvalue(self) -> float:
        """Largest real part of the eigenvalues [1/s]; > 0 means unstable."""
        return float(self.eigenvalues.real.max())

    @property
    def stable(self) -> bool:
        return self.max_real_eigenvalue < 0.0

    def summary(self) -> str:
        """What ``creepgroan stability`` prints (:meth:`report`)."""
        return self.report()

    def to_dataset(self) -> xr.Dataset:
        """The equilibrium by state and the eigenvalues (real and imaginary parts)."""
        return xr.Dataset(
            {
                "equilibrium": ("state", np.asarray(self.equilibrium, dtype=float)),
                "eigenvalue_real": ("mode", self.eigenvalues.real, {"units": "1/s"}),
                "eigenvalue_imag": ("mode", self.eigenvalues.imag, {"units": "rad/s"}),
            },
            coords={"state": ("state", list(self.state_names))},
            attrs={
                "speed": float(self.speed),
                "normal_force": float(self.normal_force),
                "stable": int(self.stable),
                "max_real_eigenvalue": self.max_real_eigenvalue,
            },
        )

    def plot(self):
        """The eigenvalues in the complex plane (matplotlib loaded on the call)."""
        from creepgroan.plot.stability import plot_eigenvalues

        return plot_eigenvalues(self)

    def report(self) -> str:
        """A readable multi-line account (what ``creepgroan stability`` prints)."""
        lines = [
            f"speed {self.speed:g} rad/s, normal force {self.normal_force:g} N",
            "equilibrium (steady sliding):",
        ]
        lines += [
            f"  {n} = {v:.6g}" for n, v in zip(self.state_names, self.equilibrium, strict=True)
        ]
        lines.append("eigenvalues [1/s] (conjugate pairs once):")
        for lam in self.eigenvalues:
            if lam.imag < 0:
                continue
            if lam.imag == 0:
                lines.append(f"  {lam.real: .6g}")
            else:
                hz = lam.imag / (2 * np.pi)
                lines.append(f"  {lam.real: .6g} +/- {lam.imag:.6g}j  ({hz:.4g} Hz)")
        verdict = "stable" if self.stable else "unstable"
        lines.append(
            f"steady sliding is {verdict} (largest real part {self.max_real_eigenvalue:.6g} 1/s)"
        )
        return "\n".join(lines)


def stability(
    model: BrakeModel,
    *,
    speed: float | None = None,
    pressure: float | None = None,
    normal_force: float | None = None,
) -> Stability:
    """Equilibrium and Jacobian eigenvalues of ``model`` at an operating point.

    Parameters
    ----------
    model : BrakeModel
    speed : float, optional
        Motor speed [rad/s] (default: the model's, at t = 0).
    pressure : float, optional
        [bar]; or ``normal_force`` [N].
    """
    if speed is not None or pressure is not None or normal_force is not None:
        model = model.at(speed=speed, pressure=pressure, normal_force=normal_force)
    system = compile_model(model)
    y = initial_state(system, "equilibrium").state
    jac = system.jacobian(0.0, y)
    lam = np.linalg.eigvals(jac)
    lam = lam[np.argsort(-lam.real, kind="stable")]
    return Stability(
        speed=float(system.speed(0.0)),
        normal_force=float(system.normal_force(0.0)),
        equilibrium=y,
        state_names=system.mechanics.state_names + system.law.state_names,
        eigenvalues=lam,
    )


def equilibrium_states(mechanics, law, speed: float, normal_forces) -> np.ndarray:
    """Steady-sliding states at motor ``speed`` [rad/s] for each normal force [N] (Eq. 3.44).

    Rows: positions ``K^-1 B_F F_eq``, zero rates, the law's steady internal states.
    """
    forces = np.atleast_1d(np.asarray(normal_forces, dtype=float))
    v0 = mechanics.radius * speed
    f_eq = np.asarray(law.steady_friction(np.full(forces.shape, v0), forces), dtype=float)
    unit = np.linalg.solve(mechanics.stiffness, mechanics.force_vector)
    m = mechanics.n_positions
    states = np.zeros((forces.size, 2 * m + law.n_states))
    states[:, :m] = np.outer(f_eq, unit)
    for k, nk in enumerate(forces):
        states[k, 2 * m :] = law.steady_states(v0, float(nk))
    return states


def max_real_eigenvalues(mechanics, law, speed: float, normal_forces) -> np.ndarray:
    """Largest real part of the Jacobian's eigenvalues [1/s] along a line of normal forces.

    The batched path of the map: one compiled call for the Jacobians, one
    batched eigenvalue solve.
    """
    forces = np.atleast_1d(np.asarray(normal_forces, dtype=float))
    states = equilibrium_states(mechanics, law, speed, forces)
    system = CompiledSystem.from_parts(
        mechanics, law, Schedule.constant(speed), Schedule.constant(float(forces[0]))
    )
    jac = system.jacobians_at(np.full(forces.size, float(speed)), forces, states)
    return np.linalg.eigvals(jac).real.max(axis=1)


def max_real_eigenvalue(model: BrakeModel, speed: float, normal_force: float) -> float:
    """Largest real part of the Jacobian's eigenvalues at steady sliding [1/s]."""
    return stability(model, speed=speed, normal_force=normal_force).max_real_eigenvalue


def critical_normal_force(
    model: BrakeModel, speed: float, lower: float = 1e-3, upper: float = 1e6
) -> float:
    """Normal force [N] where steady sliding at ``speed`` loses stability (Hopf, II/III).

    Raises
    ------
    ParameterError
        If the stability does not change inside ``[lower, upper]``.
    """
    fa = max_real_eigenvalue(model, speed, lower)
    fb = max_real_eigenvalue(model, speed, upper)
    if fa * fb > 0:
        raise ParameterError(
            "critical_normal_force",
            f"stability does not change between {lower:g} N and {upper:g} N at {speed:g} rad/s",
        )
    return float(
        brentq(lambda n: max_real_eigenvalue(model, speed, n), lower, upper, xtol=1e-10, rtol=1e-12)
    )


def critical_speed(
    model: BrakeModel, normal_force: float, lower: float = 1e-3, upper: float = 10.0
) -> float:
    """Motor speed [rad/s] where steady sliding under ``normal_force`` changes stability."""
    fa = max_real_eigenvalue(model, lower, normal_force)
    fb = max_real_eigenvalue(model, upper, normal_force)
    if fa * fb > 0:
        raise ParameterError(
            "critical_speed",
            f"stability does not change between {lower:g} and {upper:g} rad/s "
            f"at {normal_force:g} N",
        )
    return float(
        brentq(lambda w: max_real_eigenvalue(model, w, normal_force), lower, upper, xtol=1e-12)
    )


def calibrate_pressure_area(model: BrakeModel, speed: float, critical_pressure: float) -> float:
    """Pressure area [m^2] that puts the II/III boundary at ``(speed, critical_pressure)``.

    The thesis reports critical pressures [bar] but not the area turning
    pressure into normal force; one reported Hopf point fixes it:
    ``A = N_c(speed) / p_c``.
    """
    if critical_pressure <= 0:
        raise ParameterError("critical_pressure", "must be > 0 bar")
    return critical_normal_force(model, speed) / (critical_pressure * BAR)
