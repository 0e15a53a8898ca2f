"""Groan probability under scattered parameters: uncertainty and sensitivity of the map.

* :mod:`.distributions`: the scattered keys, their distributions and Saltelli's design
  (Sobol, Latin hypercube or Monte Carlo samples);
* :mod:`.estimators`: binomial confidence intervals, first-order and total Sobol indices;
* :mod:`.samples`: one map task per distinct sample, run and checkpointed like map tiles;
* :mod:`.study`: :func:`groan_robustness`, which reduces the maps to probabilities,
  boundary spreads and indices; :mod:`.result`: :class:`RobustnessResult`.
"""

from creepgroan.analysis.robustness.distributions import (
    DERIVED_KEYS,
    DISTRIBUTIONS,
    METHODS,
    Design,
    Distribution,
    Scatter,
    saltelli_design,
)
from creepgroan.analysis.robustness.estimators import (
    INTERVALS,
    binomial_interval,
    sobol_indices,
    sobol_interval,
)
from creepgroan.analysis.robustness.result import RobustnessResult, sample_variable
from creepgroan.analysis.robustness.samples import (
    SampleTask,
    compute_sample,
    critical_curves,
    nominal_value,
    with_values,
)
from creepgroan.analysis.robustness.study import QUANTILES, groan_robustness

__all__ = [
    "DERIVED_KEYS",
    "DISTRIBUTIONS",
    "INTERVALS",
    "METHODS",
    "QUANTILES",
    "Design",
    "Distribution",
    "RobustnessResult",
    "SampleTask",
    "Scatter",
    "binomial_interval",
    "compute_sample",
    "critical_curves",
    "groan_robustness",
    "nominal_value",
    "saltelli_design",
    "sample_variable",
    "sobol_indices",
    "sobol_interval",
    "with_values",
]
