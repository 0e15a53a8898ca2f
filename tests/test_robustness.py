"""The robustness study's pieces against closed forms: distributions, Saltelli's design,
binomial intervals (exact coverage), Sobol indices of the Ishigami function."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

import creepgroan
from creepgroan.analysis.robustness import (
    Distribution,
    Scatter,
    binomial_interval,
    nominal_value,
    saltelli_design,
    sobol_indices,
    sobol_interval,
    with_values,
)
from creepgroan.errors import ParameterError


def test_distributions_match_their_closed_forms():
    u = np.array([0.1, 0.5, stats.norm.cdf(1.0), 0.9])
    assert np.allclose(Distribution("uniform", (2.0, 2.5)).ppf(u), 2.0 + 0.5 * u)
    normal = Distribution("normal", (0.009, 0.001)).ppf(u)
    assert normal[1] == pytest.approx(0.009) and normal[2] == pytest.approx(0.010)
    logn = Distribution("lognormal", (0.025, 0.2))
    assert logn.ppf(0.5) == pytest.approx(0.025)
    assert logn.ppf(stats.norm.cdf(1.0)) == pytest.approx(0.025 * math.exp(0.2))
    trunc = Distribution("truncnormal", (2.2, 0.5, 2.0, 2.5))
    x = trunc.ppf(np.linspace(0.001, 0.999, 50))
    assert np.all((x >= 2.0) & (x <= 2.5)) and np.all(np.diff(x) > 0)
    assert np.allclose(trunc.cdf(x), np.linspace(0.001, 0.999, 50))
    # zero scatter: a constant, whatever the probability
    for d in (Distribution("normal", (3.0, 0.0)), Distribution("uniform", (3.0, 3.0))):
        assert d.constant and np.all(d.ppf([1e-9, 0.5, 1 - 1e-9]) == 3.0)
    with pytest.raises(ParameterError, match="LO <= HI"):
        Distribution("uniform", (2.5, 2.0))
    with pytest.raises(ParameterError, match="allowed: normal"):
        Distribution("beta", (1.0, 2.0))


@pytest.mark.parametrize("method", ["sobol", "lhs", "mc"])
def test_saltelli_design_has_the_right_marginals_and_columns(method):
    scatter = [
        Scatter("shaft.damping", Distribution("uniform", (2.0, 2.5))),
        Scatter("friction.stribeck_velocity", Distribution("normal", (0.025, 0.002))),
    ]
    d = saltelli_design(scatter, 512, method, seed=3)
    for m in (d.a, d.b):
        assert m.shape == (512, 2)
        assert stats.kstest((m[:, 0] - 2.0) / 0.5, "uniform").pvalue > 1e-3
        assert stats.kstest((m[:, 1] - 0.025) / 0.002, "norm").pvalue > 1e-3
    # A and B independent (different columns of one design)
    assert abs(np.corrcoef(d.a[:, 0], d.b[:, 0])[0, 1]) < 0.15
    for i in range(2):
        assert np.array_equal(d.ab[i][:, i], d.b[:, i])
        assert np.array_equal(np.delete(d.ab[i], i, axis=1), np.delete(d.a, i, axis=1))
    again = saltelli_design(scatter, 512, method, seed=3)
    assert again.rows().tobytes() == d.rows().tobytes()


def test_binomial_intervals_closed_forms_and_exact_coverage():
    z = stats.norm.ppf(0.975)
    lo, hi = binomial_interval(0, 10, 0.95, "wilson")
    assert lo == 0.0 and hi == pytest.approx(z * z / (10 + z * z))
    lo, hi = binomial_interval(0, 10, 0.95, "clopper-pearson")
    assert lo == 0.0 and hi == pytest.approx(1 - 0.025 ** (1 / 10))
    lo, hi = binomial_interval(10, 10, 0.95, "clopper-pearson")
    assert hi == 1.0 and lo == pytest.approx(0.025 ** (1 / 10))
    # coverage over the true probability, computed exactly from the binomial law
    n = 40
    k = np.arange(n + 1)
    cover = {}
    for method in ("wilson", "clopper-pearson"):
        lo, hi = binomial_interval(k, n, 0.95, method)
        ps = np.linspace(0.01, 0.99, 197)
        cover[method] = np.array(
            [stats.binom.pmf(k, n, p)[(lo <= p) & (p <= hi)].sum() for p in ps]
        )
    assert cover["clopper-pearson"].min() >= 0.95  # exact: never below the level
    assert abs(cover["wilson"].mean() - 0.95) < 0.01  # Wilson: about the level on average
    lo, hi = binomial_interval([3], [0])
    assert np.isnan(lo[0]) and np.isnan(hi[0])


def ishigami(x, a=7.0, b=0.1):
    return np.sin(x[..., 0]) + a * np.sin(x[..., 1]) ** 2 + b * x[..., 2] ** 4 * np.sin(x[..., 0])


def test_sobol_indices_of_the_ishigami_function():
    a, b = 7.0, 0.1
    var = a**2 / 8 + b * math.pi**4 / 5 + b**2 * math.pi**8 / 18 + 0.5
    v1 = 0.5 * (1 + b * math.pi**4 / 5) ** 2
    v2 = a**2 / 8
    v13 = b**2 * math.pi**8 * (1 / 18 - 1 / 50)
    first = np.array([v1, v2, 0.0]) / var
    total = np.array([v1 + v13, v2, v13]) / var
    pi = math.pi
    scatter = [Scatter(f"x.x{i}", Distribution("uniform", (-pi, pi))) for i in range(3)]
    for method, n in (("sobol", 2**13), ("lhs", 2**14)):
        d = saltelli_design(scatter, n, method, seed=1)
        s1, st = sobol_indices(ishigami(d.a), ishigami(d.b), ishigami(d.ab))
        assert np.all(np.abs(s1 - first) < 0.02), (method, s1, first)
        assert np.all(np.abs(st - total) < 0.02), (method, st, total)
    d = saltelli_design(scatter, 2**10, "mc", seed=2)
    c1, ct = sobol_interval(ishigami(d.a), ishigami(d.b), ishigami(d.ab), resamples=100)
    assert np.all((c1[:, 0] < first + 0.05) & (first - 0.05 < c1[:, 1]))
    assert np.all((ct[:, 0] < total + 0.05) & (total - 0.05 < ct[:, 1]))


def test_model_file_keys_set_the_parts():
    ideal = creepgroan.load_preset("idealized-brake")
    m = with_values(
        ideal,
        ("shaft.damping", "friction.mu_difference", "friction.mu_dynamic", "pad.mass"),
        (2.3, 0.012, 0.3, 5.0),
    )
    assert m.structure.shaft.damping == 2.3 and m.structure.pad.mass == 5.0
    assert m.friction.mu_dynamic == 0.3 and m.friction.mu_static == pytest.approx(0.312)
    assert nominal_value(ideal, "friction.mu_difference") == pytest.approx(0.009)
    real = creepgroan.load_preset("real-brake")
    r = with_values(real, ("modes[1].alpha", "brake.pressure_area"), (0.08, 2e-3))
    assert r.structure.modes[1].alpha == 0.08 and r.pressure_area == 2e-3
    assert r.structure.modes[0] == real.structure.modes[0]
    with pytest.raises(ParameterError, match="allowed"):
        with_values(ideal, ("pad.weight",), (1.0,))
    with pytest.raises(ParameterError, match="must be"):
        with_values(ideal, ("shaft.damping",), (-1.0,))
    with pytest.raises(ParameterError, match="operating point"):
        Scatter("operating.speed", Distribution("uniform", (0.1, 0.2)))
