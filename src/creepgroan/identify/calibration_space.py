"""The free parameters of a calibration and the residuals of the measured points.

:class:`ParameterSpace` maps the free model-file keys to a unit box (log scale for positive
keys) and back; :func:`default_bounds` gives a key's search range around its value; the
evaluator turns a parameter vector into the residuals of the measured boundary points, with a
warm start at the previous boundary, and the finite-difference Jacobian of them. Part of
:mod:`creepgroan.identify.calibration`, which re-exports the public names.
"""

from __future__ import annotations

import copy
import re
import tomllib
import warnings
from collections.abc import Mapping, Sequence

import numpy as np

from creepgroan.errors import ParameterError
from creepgroan.identify.boundaries import model_boundary
from creepgroan.io.calibration_points import CalibrationPoint
from creepgroan.io.model_file import apply_overrides, dump_model, parse_model
from creepgroan.models import BrakeModel

#: Relative finite-difference step of the Jacobian.
FD_STEP = 1e-2

#: Physical limits of some keys (a default bound never leaves them).
_LIMITS = {
    "friction.mu_static": (1e-3, 1.5),
    "friction.mu_dynamic": (1e-3, 1.5),
    "friction.stribeck_exponent": (0.25, 4.0),
}


def _key_value(tree: Mapping, key: str):

    node = tree
    for part in key.split("."):
        m = re.fullmatch(r"([A-Za-z_][A-Za-z0-9_-]*)(?:\[(\d+)\])?", part)
        if m is None or not isinstance(node, Mapping) or m.group(1) not in node:
            return None
        node = node[m.group(1)]
        if m.group(2) is not None:
            i = int(m.group(2))
            if not isinstance(node, list) or i >= len(node):
                return None
            node = node[i]
    return node


class ParameterSpace:
    """Free model-file keys of a model, in and out of the model.

    Parameters
    ----------
    model : BrakeModel
        The start model; its file tree is the template.
    keys : sequence of str
        Model-file keys (``brake.pressure_area``, ``friction.mu_static``, ``modes[1].alpha``).
    bounds : mapping, optional
        ``key -> (lo, hi)`` in the key's model-file unit; default :func:`default_bounds`.
    """

    def __init__(self, model: BrakeModel, keys: Sequence[str], bounds: Mapping | None = None):

        if not keys:
            raise ParameterError("--free", "give at least one parameter to fit")
        if len(set(keys)) != len(keys):
            raise ParameterError("--free", f"a key is given twice: {', '.join(keys)}")
        self.model = model
        self.tree = tomllib.loads(dump_model(model.replace(calibration=None)))
        self.keys = tuple(keys)
        start = []
        for key in self.keys:
            value = _key_value(self.tree, key)
            if value is None:
                raise ParameterError(
                    f"--free {key}",
                    f"not a parameter of this model (its keys: {', '.join(self.numeric_keys())})",
                )
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ParameterError(f"--free {key}", f"not a number ({value!r}); cannot fit it")
            if not value > 0:
                raise ParameterError(
                    f"--free {key}",
                    f"the start value is {value!r}; a fitted parameter must start > 0 "
                    "(set one with --set)",
                )
            start.append(float(value))
        self.start = np.array(start)
        bounds = dict(bounds or {})
        for key in bounds:
            if key not in self.keys:
                raise ParameterError(f"--bounds {key}", f"not a free parameter ({', '.join(keys)})")
        lo, hi = [], []
        for key, p0 in zip(self.keys, self.start, strict=True):
            a, b = bounds.get(key, default_bounds(key, p0))
            if not (0 < a < b) or not (a <= p0 <= b):
                raise ParameterError(
                    f"--bounds {key}",
                    f"needs 0 < lo < hi around the start value {p0:g}, got {a:g}:{b:g}",
                )
            lo.append(a)
            hi.append(b)
        self.lower = np.array(lo)
        self.upper = np.array(hi)

    def numeric_keys(self) -> list[str]:
        out = []
        for section, body in self.tree.items():
            if section in ("meta", "operating", "model"):
                continue
            items = (
                [(f"{section}[{i}]", b) for i, b in enumerate(body)]
                if isinstance(body, list)
                else [(section, body)]
            )
            for prefix, b in items:
                for k, v in b.items():
                    if isinstance(v, int | float) and not isinstance(v, bool):
                        out.append(f"{prefix}.{k}")
        return out

    def values(self, theta) -> np.ndarray:
        return self.start * np.exp(np.asarray(theta, dtype=float))

    def theta(self, values) -> np.ndarray:
        return np.log(np.asarray(values, dtype=float) / self.start)

    @property
    def theta_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.theta(self.lower), self.theta(self.upper)

    def model_at(self, values, overrides: Sequence[str] = ()) -> BrakeModel:
        """The model with the free parameters at ``values`` (and per-point overrides)."""

        tree = copy.deepcopy(self.tree)
        items = [f"{k}={float(v)!r}" for k, v in zip(self.keys, values, strict=True)]
        tree = apply_overrides(tree, [*items, *overrides])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # mu_s < mu_d while searching: judged on the result
            return parse_model(tree, self.model.name)


def default_bounds(key: str, value: float) -> tuple[float, float]:
    """Default bounds of a free parameter: a factor 10 either way, inside physical limits."""
    lo, hi = value / 10.0, value * 10.0
    if key in _LIMITS:
        a, b = _LIMITS[key]
        lo, hi = max(lo, min(a, value)), min(hi, max(b, value))
    return lo, hi


class _Evaluator:
    """Residuals of the points for given parameters, with warm starts and a count.

    The warm start of point ``i`` is its boundary at the nearest parameters evaluated so
    far; once a Jacobian is known (:meth:`learn`), moved to the new parameters along it
    (first order), with the I/II bracket sized to the expected error of that prediction.
    """

    def __init__(self, space: ParameterSpace, points: Sequence[CalibrationPoint], rel_tol: float):
        self.space = space
        self.points = list(points)
        self.rel_tol = rel_tol
        self.evaluations = 0
        self._cache: dict[tuple, float] = {}
        #: per point: evaluated (theta, boundary) pairs
        self._seen: dict[int, list[tuple[np.ndarray, float]]] = {}
        #: per point: d log(boundary) / d theta, from the last Jacobian
        self._slope: dict[int, np.ndarray] = {}

    def learn(self, jac: np.ndarray, theta, indices: Sequence[int] | None = None) -> None:
        """Take the slopes of the boundaries from a residual Jacobian at ``theta``."""
        idx = range(len(self.points)) if indices is None else indices
        y = self.predict(self.space.values(theta), list(idx))
        for row, i, yi in zip(np.asarray(jac), idx, y, strict=True):
            pt = self.points[i]
            # r = w (y - m) / m: d log y / d theta = dr/dtheta * m / (w y)
            self._slope[i] = np.asarray(row, float) * pt.measured / (pt.weight * yi)

    def _start(self, i: int, theta: np.ndarray) -> tuple[float | None, float | None]:
        seen = self._seen.get(i)
        if not seen:
            return None, None
        th, y = min(seen, key=lambda e: float(np.sum((e[0] - theta) ** 2)))
        slope = self._slope.get(i)
        if slope is None:
            return y, None
        step = slope @ (theta - th)
        # the error of a first-order move: a fraction of the move (curvature, a stale
        # slope), and not below a few tolerances
        return y * float(np.exp(step)), 0.25 * abs(float(step)) + 2 * self.rel_tol

    def predict(self, values, indices: Sequence[int] | None = None) -> np.ndarray:
        idx = range(len(self.points)) if indices is None else indices
        vkey = tuple(np.round(np.asarray(values, float), 15))
        theta = self.space.theta(values)
        out = np.empty(len(idx))
        models: dict[tuple, BrakeModel] = {}
        for j, i in enumerate(idx):
            if (vkey, i) in self._cache:
                out[j] = self._cache[vkey, i]
                continue
            pt = self.points[i]
            if pt.overrides not in models:
                models[pt.overrides] = self.space.model_at(values, pt.overrides)
            guess, spread = self._start(i, theta)
            y = model_boundary(models[pt.overrides], pt, guess, rel_tol=self.rel_tol, spread=spread)
            self._seen.setdefault(i, []).append((theta, y))
            self._cache[vkey, i] = out[j] = y
            self.evaluations += 1
        return out

    def residuals(self, values, indices=None) -> np.ndarray:
        idx = list(range(len(self.points))) if indices is None else list(indices)
        y = self.predict(values, idx)
        meas = np.array([self.points[i].measured for i in idx])
        w = np.array([self.points[i].weight for i in idx])
        return w * (y - meas) / meas


def _fd_jacobian(fun, theta, r0, hi) -> np.ndarray:
    cols = []
    for k in range(theta.size):
        h = FD_STEP if theta[k] + FD_STEP <= hi[k] else -FD_STEP
        t = theta.copy()
        t[k] += h
        cols.append((fun(t) - r0) / h)
    return np.column_stack(cols)
