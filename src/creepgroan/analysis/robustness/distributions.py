"""Scattered parameters and the sampling design of a robustness study.

A scattered parameter is a model-file key (``shaft.damping``, ``friction.mu_static``,
``modes[2].alpha``, as ``--set`` takes it) with a distribution of its value in the key's
model-file unit (SI; see :mod:`creepgroan.io.units`). The derived key
``friction.mu_difference`` scatters ``mu_static - mu_dynamic`` (``mu_static`` is set to
``mu_dynamic + value`` after every plain key is applied).

The design is Saltelli's (2002, 2010) for the variance-based sensitivity indices: two
independent sample matrices ``A`` and ``B`` of ``n`` rows and, for each parameter ``i``,
the matrix ``A_B^(i)`` (``A`` with its column ``i`` taken from ``B``): ``n (d + 2)`` model
evaluations. ``A`` and ``B`` are drawn on the unit hypercube by a scrambled Sobol sequence,
a Latin hypercube (both :mod:`scipy.stats.qmc`) or plain Monte Carlo, as the two halves of
one ``2 d``-dimensional design, and turned into values by each distribution's inverse
cumulative distribution function (:mod:`scipy.stats` ``ppf``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats
from scipy.stats import qmc

from creepgroan.errors import ParameterError

__all__ = [
    "DERIVED_KEYS",
    "DISTRIBUTIONS",
    "METHODS",
    "Design",
    "Distribution",
    "Scatter",
    "saltelli_design",
]

#: Distribution kinds and the names of their parameters (in the order of ``KIND:A:B...``).
DISTRIBUTIONS: dict[str, tuple[str, ...]] = {
    "normal": ("mean", "sd"),
    "uniform": ("lo", "hi"),
    "lognormal": ("median", "sigma"),
    "truncnormal": ("mean", "sd", "lo", "hi"),
}

#: Keys that are not model-file keys but set one: ``friction.mu_difference`` is
#: ``mu_static - mu_dynamic``.
DERIVED_KEYS = ("friction.mu_difference",)

#: Sampling methods of the unit hypercube.
METHODS = ("sobol", "lhs", "mc")

#: Unit-cube samples are kept this far inside (0, 1) so that unbounded laws stay finite.
_EDGE = 1e-12


@dataclass(frozen=True)
class Distribution:
    """The distribution of one scattered value.

    Parameters
    ----------
    kind : {"normal", "uniform", "lognormal", "truncnormal"}
    params : tuple of float
        ``normal``: mean, standard deviation (>= 0); ``uniform``: lower, upper bound
        (``lo <= hi``); ``lognormal``: median (> 0) and sigma (>= 0) of the logarithm;
        ``truncnormal``: mean, standard deviation (>= 0) and the bounds ``lo < hi`` of the
        normal law cut to ``[lo, hi]``. A zero spread (``sd = 0``, ``lo = hi``,
        ``sigma = 0``) gives a constant: zero scatter.
    """

    kind: str
    params: tuple[float, ...]

    def __post_init__(self) -> None:
        if self.kind not in DISTRIBUTIONS:
            raise ParameterError(
                "distribution",
                f"unknown kind {self.kind!r}; allowed: {', '.join(DISTRIBUTIONS)}",
            )
        names = DISTRIBUTIONS[self.kind]
        p = tuple(float(x) for x in self.params)
        if len(p) != len(names):
            raise ParameterError(
                "distribution",
                f"{self.kind} takes {len(names)} numbers ({':'.join(names).upper()}), got {len(p)}",
            )
        if not all(math.isfinite(x) for x in p):
            raise ParameterError("distribution", f"{self.kind}: the numbers must be finite")
        object.__setattr__(self, "params", p)
        if self.kind in ("normal", "truncnormal") and p[1] < 0:
            raise ParameterError("distribution", f"{self.kind}: SD must be >= 0, got {p[1]:g}")
        if self.kind == "uniform" and p[1] < p[0]:
            raise ParameterError("distribution", f"uniform: needs LO <= HI, got {p[0]:g}:{p[1]:g}")
        if self.kind == "lognormal" and (p[0] <= 0 or p[1] < 0):
            raise ParameterError(
                "distribution", "lognormal: needs MEDIAN > 0 and SIGMA >= 0 (of the logarithm)"
            )
        if self.kind == "truncnormal":
            if not p[2] < p[3]:
                raise ParameterError(
                    "distribution", f"truncnormal: needs LO < HI, got {p[2]:g}:{p[3]:g}"
                )
            if p[1] == 0 and not p[2] <= p[0] <= p[3]:
                raise ParameterError(
                    "distribution", "truncnormal: with SD = 0 the MEAN must lie in [LO, HI]"
                )

    @property
    def constant(self) -> bool:
        """True for zero scatter (every sample takes the same value)."""
        p = self.params
        return (self.kind == "uniform" and p[0] == p[1]) or (self.kind != "uniform" and p[1] == 0)

    def _frozen(self):
        p = self.params
        if self.kind == "normal":
            return stats.norm(loc=p[0], scale=p[1])
        if self.kind == "uniform":
            return stats.uniform(loc=p[0], scale=p[1] - p[0])
        if self.kind == "lognormal":
            return stats.lognorm(s=p[1], scale=p[0])
        return stats.truncnorm((p[2] - p[0]) / p[1], (p[3] - p[0]) / p[1], loc=p[0], scale=p[1])

    def _constant_value(self) -> float:
        return self.params[0]

    def ppf(self, u) -> np.ndarray:
        """Values at the probabilities ``u`` in (0, 1) (the inverse of :meth:`cdf`)."""
        u = np.clip(np.asarray(u, dtype=float), _EDGE, 1.0 - _EDGE)
        if self.constant:
            return np.full(u.shape, self._constant_value())
        return np.asarray(self._frozen().ppf(u), dtype=float)

    def cdf(self, x) -> np.ndarray:
        """``P(X <= x)``."""
        x = np.asarray(x, dtype=float)
        if self.constant:
            return (x >= self._constant_value()).astype(float)
        return np.asarray(self._frozen().cdf(x), dtype=float)

    @property
    def text(self) -> str:
        """``KIND:A:B...`` as the command takes it (model-file units)."""
        return ":".join([self.kind, *(f"{x:.12g}" for x in self.params)])


@dataclass(frozen=True)
class Scatter:
    """A model-file key and the distribution of its value (in the key's model-file unit).

    Parameters
    ----------
    key : str
        ``SECTION.KEY`` as ``--set`` takes it, or a key of :data:`DERIVED_KEYS`.
    distribution : Distribution
        In the key's model-file unit.
    units : str, optional
        That unit as a UDUNITS string (``"N*m*s"``, ``"m/s"``, ``"1"``), written on the
        result's variables of this parameter. :func:`creepgroan.io.scatter.parse_scatter`
        fills it from the model-file unit table; None: not known (those variables then
        carry no ``units``).
    what : str
        What the quantity is, in words (``"a torsional damping"``), for long names.
    """

    key: str
    distribution: Distribution
    units: str | None = None
    what: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.key, str) or "." not in self.key:
            raise ParameterError(
                "scatter", f"expected a model-file key SECTION.KEY, got {self.key!r}"
            )
        if self.key.startswith("operating."):
            raise ParameterError(
                f"scatter {self.key}",
                "the map sets the operating point; scatter a parameter of the brake",
            )
        if not isinstance(self.distribution, Distribution):
            raise ParameterError(f"scatter {self.key}", "needs a Distribution")
        if self.units is not None and not isinstance(self.units, str):
            raise ParameterError(f"scatter {self.key}", "units must be a string or None")


@dataclass(frozen=True)
class Design:
    """Saltelli's sample matrices, as parameter values.

    Attributes
    ----------
    a, b : numpy.ndarray
        ``(n, d)``: two independent samples of the parameters.
    ab : numpy.ndarray
        ``(d, n, d)``: ``ab[i]`` is ``a`` with column ``i`` from ``b``.
    """

    a: np.ndarray
    b: np.ndarray
    ab: np.ndarray

    @property
    def n(self) -> int:
        return int(self.a.shape[0])

    def rows(self) -> np.ndarray:
        """All ``n (d + 2)`` rows: ``A``, ``B``, then ``A_B^(1)`` ... ``A_B^(d)``."""
        return np.concatenate([self.a, self.b, *self.ab])


def unit_samples(n: int, d: int, method: str, seed: int) -> np.ndarray:
    """``(n, d)`` points of the unit hypercube by ``method`` (reproducible for ``seed``)."""
    if method == "sobol":
        engine = qmc.Sobol(d, scramble=True, rng=np.random.default_rng(seed))
        # The first n points of a 2^m sequence (balance is a property of whole powers of 2).
        return engine.random_base2(max(0, math.ceil(math.log2(n))))[:n]
    if method == "lhs":
        return qmc.LatinHypercube(d, rng=np.random.default_rng(seed)).random(n)
    if method == "mc":
        return np.random.default_rng(seed).random((n, d))
    raise ParameterError("method", f"unknown sampling method {method!r}; allowed: sobol, lhs, mc")


def saltelli_design(
    scatter: tuple[Scatter, ...] | list[Scatter], n: int, method: str = "sobol", seed: int = 0
) -> Design:
    """Saltelli's matrices ``A``, ``B``, ``A_B^(i)`` of ``n`` rows for the parameters.

    ``A`` and ``B`` are the two halves of one ``2 d``-dimensional design on the unit
    hypercube, mapped through each distribution's ``ppf``.
    """
    d = len(scatter)
    if d < 1:
        raise ParameterError("scatter", "give at least one scattered parameter")
    if int(n) != n or n < 2:
        raise ParameterError("samples", f"needs an integer >= 2, got {n!r}")
    u = unit_samples(int(n), 2 * d, method, int(seed))
    values = np.column_stack(
        [s.distribution.ppf(u[:, j]) for j, s in enumerate([*scatter, *scatter])]
    )
    a, b = values[:, :d], values[:, d:]
    ab = np.repeat(a[None, :, :], d, axis=0)
    for i in range(d):
        ab[i, :, i] = b[:, i]
    return Design(a, b, ab)
