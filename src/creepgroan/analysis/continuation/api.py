"""The library face of ``creepgroan continuation``: a branch of orbits over a range."""

from __future__ import annotations

import math
import time

import numpy as np

from creepgroan.analysis.continuation.driver import ContinuationSettings, continue_orbits
from creepgroan.analysis.continuation.family import Family
from creepgroan.analysis.continuation.result import Branch
from creepgroan.errors import ParameterError
from creepgroan.models import BrakeModel


def continuation(
    model: BrakeModel,
    parameter: str,
    lo: float,
    hi: float,
    *,
    speed: float | None = None,
    pressure: float | None = None,
    normal_force: float | None = None,
    settings: ContinuationSettings | None = None,
    progress=None,
) -> Branch:
    """The branch of periodic orbits born at the Hopf point inside ``parameter`` in ``[lo, hi]``.

    Parameters
    ----------
    model : BrakeModel
        With a smooth friction law (bristle, Dahl, ...): the branch born at the Hopf
        point; or a set-valued one (Coulomb, Stribeck): the branch of stick-slip orbits
        of the switch method (:mod:`.switch_family`), from a simulated cycle to its fold.
    parameter : str
        ``speed`` [rad/s], ``pressure`` [bar], ``normal_force`` [N] or a model-file
        key ``section.key`` (SI).
    lo, hi : float
        The range; for a smooth law it must contain the Hopf point (steady sliding
        changes stability), for a set-valued law a stick-slip cycle.
    speed, pressure, normal_force : float, optional
        The operating values held (default: the model's).
    settings : ContinuationSettings, optional
    progress : callable, optional
        ``f(done, total)`` after each orbit.

    Returns
    -------
    Branch
    """
    for name, v in (("lo", lo), ("hi", hi)):
        if not math.isfinite(v):
            raise ParameterError(f"continuation.{name}", f"must be finite, got {v}")
    if not hi > lo:
        raise ParameterError("continuation", f"needs A < B in the range A:B, got {lo:g}:{hi:g}")
    if parameter == speed_name() and speed is not None:
        raise ParameterError("--at", "speed is the continuation parameter; hold the load instead")
    if parameter in ("pressure", "normal_force") and (
        pressure is not None or normal_force is not None
    ):
        raise ParameterError(
            "--at", "the load is the continuation parameter; hold the speed instead"
        )
    if parameter in ("speed", "pressure", "normal_force") and lo < 0:
        raise ParameterError(f"--{parameter.replace('_', '-')}", "must be >= 0")
    t0 = time.perf_counter()
    if model.friction.set_valued:
        from creepgroan.analysis.continuation.switch_family import switch_continuation

        fam = Family.of(model, parameter, speed=speed, pressure=pressure,
                        normal_force=normal_force, set_valued=True)  # fmt: skip
        return switch_continuation(model, fam, lo, hi, settings, progress)
    fam = Family.of(model, parameter, speed=speed, pressure=pressure, normal_force=normal_force)
    points, (p_h, lam), events, sh = continue_orbits(fam, lo, hi, settings, progress)
    orbits = [p.orbit for p in points]
    n = sh.n
    t_h = 2 * math.pi / abs(lam.imag)
    jac = fam.jacobian_at_equilibrium(p_h)
    mu_h = np.exp(np.linalg.eigvals(jac) * t_h)
    mu_h = mu_h[np.argsort(-np.abs(mu_h), kind="stable")]
    w_h, _ = fam.operating(p_h)
    sys_h = fam.system(p_h)
    inside = [o for o in orbits if lo <= o.parameter <= hi]
    mult = np.array([mu_h] + [o.multipliers for o in inside]).reshape(-1, n)
    fixed = {}
    if parameter != "speed":
        fixed["speed"] = fam.speed
    if parameter not in ("pressure", "normal_force"):
        fixed[fam.load_kind] = fam.load
    return Branch(
        parameter_name=parameter,
        unit=fam.unit,
        parameter=np.array([p_h] + [o.parameter for o in inside]),
        period=np.array([t_h] + [o.period for o in inside]),
        amplitude=np.array([0.0] + [o.amplitude for o in inside]),
        min_speed=np.array([sys_h.mechanics.radius * w_h] + [o.min_speed for o in inside]),
        stable=np.array([False] + [o.stable for o in inside]),
        multipliers=mult,
        trivial_error=np.array([0.0] + [abs(o.trivial - 1.0) for o in inside]),
        hopf=float(p_h),
        hopf_frequency=float(abs(lam.imag) / (2 * math.pi)),
        events={k: [dict(e, index=e["index"] + 1) for e in v if lo <= e["parameter"] <= hi]
                for k, v in events.items()},
        fixed=fixed,
        model_name=model.name,
        bounds=(float(lo), float(hi)),
        seconds=time.perf_counter() - t0,
    )  # fmt: skip


def speed_name() -> str:
    return "speed"
