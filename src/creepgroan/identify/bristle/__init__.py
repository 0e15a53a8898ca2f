"""Bristle-law identification from a measured stick-slip record (thesis 4.2, Eq. 4.2-4.3).

The five parameters of the bristle (LuGre) law,
``X = (mu_d, mu_s - mu_d, v_s, sigma0, sigma1)`` (Table 4.3), are found by
minimising the objective of Eq. 4.2,

    W(X) = sqrt( sum_i  omega0^2 (dtheta_exp,i - dtheta_sim,i)^2
                      + (dtheta_dot_exp,i - dtheta_dot_sim,i)^2 ),   omega0^2 = k_theta / I,

over a measured record of the shaft torsion angle and its rate. The weight
``omega0`` turns an angle error into a rate error of the same size for a
harmonic motion at the shaft's natural frequency, so both channels count alike.
Each evaluation simulates the structure of the given model (any of one-dof,
two-dof, chain, modal) with the candidate law by the compiled Radau IIA
integrator (:func:`creepgroan.solvers.smooth.integrate`), sampled at the
record's own times, from the initial state of Eq. 4.3 built from the record's
first samples (:func:`record_initial_state`).

Search
------
The parameters live in a box (:func:`default_bounds`); ``v_s``, ``sigma0`` and
``sigma1`` are searched on a log scale, ``mu_d`` and ``mu_s - mu_d`` on a
linear one. Every global method works in the unit cube of that box and is an
object of the :data:`METHODS` registry:

* ``"cma"`` (default): CMA-ES (the ``cma`` package);
* ``"ga-100"``: the thesis' genetic algorithm with 100 individuals for 50 generations
  (:class:`PopulationGA`), the population five parameters need;
* ``"de"``: differential evolution (:func:`scipy.optimize.differential_evolution`);
* ``"ga"``: the thesis' binary genetic algorithm with Table 4.2's settings (200
  generations, 10 individuals, generation gap 0.8, mutation probability 0.7), written
  after the MATLAB (Sheffield) genetic algorithm toolbox it names. Its 10 individuals
  lose their diversity early: it often ends in a local minimum (``docs/identification.md``
  compares the methods on a 1-DOF record).

All are followed by a local polish: :func:`scipy.optimize.least_squares` on the
residual vector ``e`` of Eq. 4.2 at a tighter integrator tolerance, which also
estimates the initial angle and rate of Eq. 4.3 (the record's first samples
are noisy, and a start off by the noise biases the fit). Everything
is seeded (same seed, same result, whatever the number of worker processes);
evaluations of a population run in parallel worker processes.

Uncertainty
-----------
At the optimum the Gauss-Newton covariance ``s^2 (J^T J)^-1`` (``J`` the
Jacobian of the residuals, ``s^2`` the residual variance) is inflated by the
integrated autocorrelation time of the residuals (model error makes residuals
correlated; white measurement noise leaves the factor at 1) and turned into
95 % intervals. A parameter whose relative 95 % half-width exceeds 30 %, whose
estimate sits on a bound of the box, or whose Jacobian column the others
explain (singular ``J^T J``) is marked ``weakly_determined``: the record does
not fix it, and another value would fit as well.

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

from creepgroan.identify.bristle.driver import BristleIdentification, identify_bristle, parse_bounds
from creepgroan.identify.bristle.objective import BristleObjective
from creepgroan.identify.bristle.optimisers import (
    CMAES,
    METHODS,
    DifferentialEvolution,
    GeneticAlgorithm,
    GlobalResult,
    PopulationGA,
    with_budget,
)
from creepgroan.identify.bristle.parameters import PARAMETERS, ParameterSpec, SearchSpace
from creepgroan.identify.bristle.record import (
    Record,
    check_stick_start,
    default_bounds,
    initial_values,
    prepare_record,
    record_initial_state,
    simulate_from_record,
)
from creepgroan.identify.bristle.uncertainty import ParameterEstimate, autocorrelation_time

__all__ = [
    "CMAES",
    "METHODS",
    "PARAMETERS",
    "BristleIdentification",
    "BristleObjective",
    "DifferentialEvolution",
    "GeneticAlgorithm",
    "GlobalResult",
    "ParameterEstimate",
    "ParameterSpec",
    "PopulationGA",
    "Record",
    "SearchSpace",
    "autocorrelation_time",
    "check_stick_start",
    "default_bounds",
    "identify_bristle",
    "initial_values",
    "parse_bounds",
    "prepare_record",
    "record_initial_state",
    "simulate_from_record",
    "with_budget",
]
