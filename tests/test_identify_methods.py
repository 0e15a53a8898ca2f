"""Which global method finds the bristle parameters: the thesis' GA needs a larger population.

Table 4.2's genetic algorithm (10 individuals, 200 generations) loses its population's
diversity within a few generations and then only mutates around the basin it first fell
into: on a 1-DOF stick-slip record it ends far from the optimum (mu_s - mu_d off by about
300 %), where the same algorithm with 100 individuals (:class:`PopulationGA`) recovers all
five parameters. More generations do not mend it, more individuals do: shown first on a
function with a known global minimum among many local ones, then on the record.
"""

from __future__ import annotations

import numpy as np
import pytest

import creepgroan as cg
from creepgroan.identify.bristle import (
    METHODS,
    GeneticAlgorithm,
    PopulationGA,
    identify_bristle,
)

#: Table 4.3: X = (mu_d, mu_s - mu_d, v_s, sigma0, sigma1).
TRUTH = np.array([0.325, 0.009, 0.025, 3.97e8, 3.84e5])
CENTRE = np.array([0.72, 0.15, 0.47, 0.65, 0.72])


def _rastrigin(u):
    """Global minimum 0 at CENTRE; a local minimum every 0.25 of the cube along each axis."""
    z = 4.0 * (np.atleast_2d(u) - CENTRE)
    return np.sum(z**2 + 1.0 - np.cos(2 * np.pi * z), axis=1)


def _hits(method, seeds=range(20)) -> int:
    """Seeded runs that end in the global basin."""
    found = 0
    for seed in seeds:
        res = method.minimize(_rastrigin, 5, np.random.default_rng(seed))
        found += bool(np.max(np.abs(4.0 * (res.u - CENTRE))) < 0.25)
    return found


def test_the_population_not_the_budget_decides_whether_the_ga_finds_the_global_minimum():
    table_4_2 = _hits(GeneticAlgorithm())  # 1610 evaluations
    long_run = _hits(GeneticAlgorithm(generations=1000))  # 8010 evaluations, same population
    large = _hits(PopulationGA(generations=16))  # 1380 evaluations, 100 individuals
    assert table_4_2 <= 12
    assert large >= 18
    assert large > long_run  # five times the budget does not make up for the population
    assert _hits(PopulationGA()) == 20
    assert METHODS["ga-100"] is PopulationGA and PopulationGA().budget(5) == 4100


@pytest.fixture(scope="module")
def one_dof_record():
    """0.15 s of the idealized rig reduced to one degree of freedom, 1 % noise (seed 1)."""
    model = cg.resolve_model("idealized-brake", ["model.type=one-dof"]).at(speed=0.2, pressure=9.0)
    clean = cg.simulate(model, 0.15)
    rng = np.random.default_rng(1)
    noisy = clean.copy(deep=True)
    for name in ("torsion_angle", "torsion_rate"):
        v = noisy[name].values
        noisy[name].values = v + rng.normal(0.0, 0.01 * np.ptp(v), v.size)
    return model, noisy


@pytest.mark.slow
def test_on_a_one_dof_record_the_table_4_2_ga_misses_where_the_larger_population_recovers(
    one_dof_record,
):
    model, record = one_dof_record
    small = identify_bristle(record, model, method=GeneticAlgorithm(), seed=0)
    large = identify_bristle(record, model, method=PopulationGA(), seed=0)
    err_small = np.abs(small.x - TRUTH) / TRUTH
    err_large = np.abs(large.x - TRUTH) / TRUTH
    # Table 4.2: a different basin (the polish cannot leave it), W well above the optimum's,
    # and the uncertainty says so: mu_s - mu_d and v_s are flagged.
    assert err_small[1] > 1.0, small.report()
    assert small.objective > 1.1 * large.objective, (small.report(), large.report())
    assert small.weakly_determined["mu_difference"], small.report()
    # 100 individuals: every parameter within 5 % (the noise allows about 3 %), none weak.
    assert np.all(err_large < 0.05), large.report()
    assert not any(large.weakly_determined.values()), large.report()
