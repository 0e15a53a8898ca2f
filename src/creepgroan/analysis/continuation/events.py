"""Special points of a branch from test functions between consecutive orbits.

* fold (saddle-node of cycles): the parameter component of the tangent changes sign;
  located at the extremum of the parabola ``p(s)`` through the three orbits around it
  (arclength ``s``). On the branch born at a subcritical Hopf point this is where the
  unstable cycle meets the stable stick-slip cycle: the I/II boundary of the map.
* period doubling: a nontrivial Floquet multiplier crosses -1 (``prod (mu + 1)``
  changes sign);
* torus (Neimark-Sacker): a complex pair of multipliers crosses the unit circle
  (the count of multipliers outside it changes by two, with complex ones);
* grazing: the least sliding velocity over the orbit reaches ``grazing_level r Omega0``
  (zero by default): the cycle first touches stick.

Between the two orbits around a sign change the test function is interpolated
linearly in the arclength, the parameter, period and amplitude with it (a parabola
through three orbits for the fold).
"""

from __future__ import annotations

import numpy as np

EVENT_KINDS = ("fold", "grazing", "period_doubling", "torus")


def _interp(points, k: int, frac: float) -> dict:
    a, b = points[k].orbit, points[k + 1].orbit
    lerp = lambda u, v: float(u + frac * (v - u))  # noqa: E731
    return {
        "parameter": lerp(a.parameter, b.parameter),
        "period": lerp(a.period, b.period),
        "amplitude": lerp(a.amplitude, b.amplitude),
        "arclength": lerp(points[k].arclength, points[k + 1].arclength),
        "index": k,
    }


def _zero(fa: float, fb: float) -> float:
    return float(fa / (fa - fb)) if fa != fb else 0.5


def _fold_at(points, k: int) -> dict:
    """Fold between orbits ``k`` and ``k + 1``: the extremum of the parabola p(s)."""
    lo = max(0, min(k - 1 if k + 2 >= len(points) else k, len(points) - 3))
    return {**fold_of(points[lo : lo + 3]), "index": k}


def fold_of(trio) -> dict:
    """The extremum of the parabola ``p(s)`` through three orbits (arclength ``s``)."""
    s = np.array([q.arclength for q in trio])
    out = {}
    for name in ("parameter", "period", "amplitude"):
        vals = np.array([getattr(q.orbit, name) for q in trio])
        out[name] = np.polyfit(s - s[1], vals, 2)
    c = out["parameter"]
    s_star = -c[1] / (2 * c[0]) if c[0] != 0 else 0.0
    s_star = float(np.clip(s_star, s[0] - s[1], s[2] - s[1]))
    res = {name: float(np.polyval(cf, s_star)) for name, cf in out.items()}
    res["arclength"] = float(s[1] + s_star)
    return res


def _crossing_multiplier(orbit):
    """The nontrivial multiplier nearest to the unit circle."""
    mu = orbit.nontrivial
    return mu[int(np.argmin(np.abs(np.abs(mu) - 1.0)))]


def locate_events(shooter, points, settings) -> dict[str, list[dict]]:
    """Every special point between consecutive orbits (see the module docstring)."""
    found: dict[str, list[dict]] = {k: [] for k in EVENT_KINDS}
    n = shooter.n
    for k in range(len(points) - 1):
        a, b = points[k], points[k + 1]
        ta, tb = a.tangent[n + 1], b.tangent[n + 1]
        if ta * tb < 0:
            found["fold"].append(_fold_at(points, k))
        sysa = shooter.system(a.orbit.parameter)
        sysb = shooter.system(b.orbit.parameter)
        level_a = settings.grazing_level * sysa.mechanics.radius * float(sysa.speed(0.0))
        level_b = settings.grazing_level * sysb.mechanics.radius * float(sysb.speed(0.0))
        ga, gb = a.orbit.min_speed - level_a, b.orbit.min_speed - level_b
        if ga * gb < 0:
            found["grazing"].append(_interp(points, k, _zero(ga, gb)))
        pa = float(np.prod(a.orbit.nontrivial + 1.0).real)
        pb = float(np.prod(b.orbit.nontrivial + 1.0).real)
        if pa * pb < 0:
            ma, mb = _crossing_multiplier(a.orbit), _crossing_multiplier(b.orbit)
            if ma.real < 0 and mb.real < 0:
                fa, fb = abs(ma) - 1.0, abs(mb) - 1.0
                found["period_doubling"].append(_interp(points, k, _zero(fa, fb)))
        ua, ub = a.orbit.unstable_count, b.orbit.unstable_count
        if ua != ub:
            ma, mb = _crossing_multiplier(a.orbit), _crossing_multiplier(b.orbit)
            if abs(ma.imag) > 1e-9 and abs(mb.imag) > 1e-9:
                fa, fb = abs(ma) - 1.0, abs(mb) - 1.0
                found["torus"].append(_interp(points, k, _zero(fa, fb)))
    return found
