"""The global methods of the bristle identification: the thesis' binary genetic algorithm
(Table 4.2), differential evolution and CMA-ES, all in the unit cube of the search box.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from scipy.optimize import differential_evolution

from creepgroan.errors import ParameterError
from creepgroan.identify.bristle.parameters import PARAMETERS

# ---------------------------------------------------------------------------------------------
# global methods


@dataclass(frozen=True)
class GlobalResult:
    """What a global method found in the unit cube.

    Attributes
    ----------
    u : ndarray (d,)
        Best point.
    fun : float
        ``W`` there.
    n_evaluations : int
    history : ndarray (k, 2)
        ``(evaluations so far, best W so far)`` after each generation.
    message : str
    """

    u: np.ndarray
    fun: float
    n_evaluations: int
    history: np.ndarray
    message: str = ""


@dataclass(frozen=True)
class GeneticAlgorithm:
    """The thesis' binary genetic algorithm (section 4.2, Table 4.2).

    Written after the MATLAB genetic algorithm toolbox (Chipperfield et al.,
    University of Sheffield) that the thesis names, with its standard loop:

    1. ``individuals`` random binary chromosomes, ``bits`` bits per parameter,
       decoded to the box linearly or logarithmically (``v_s``, ``sigma0``,
       ``sigma1``), as the toolbox's field descriptor does;
    2. fitness by linear ranking (selective pressure 2);
    3. selection of ``round(generation_gap * individuals)`` parents by
       stochastic universal sampling;
    4. single-point crossover of consecutive pairs with probability ``crossover``;
    5. bit-flip mutation, each bit with probability ``mutation_probability /
       (bits per chromosome)``: Table 4.2's mutation probability 0.7 is the
       toolbox default ``0.7/Lind``; read as a per-bit rate it would scramble
       every chromosome each generation;
    6. fitness-based reinsertion: the offspring replace the worst parents (so
       the best ``individuals - offspring`` survive: elitism);

    for ``generations`` generations: ``individuals + generations * offspring``
    evaluations (10 + 200 * 8 = 1610 with the thesis' settings).
    """

    generations: int = 200
    individuals: int = 10
    generation_gap: float = 0.8
    mutation_probability: float = 0.7
    crossover: float = 0.7
    bits: int = 20
    name: ClassVar[str] = "ga"

    def __post_init__(self) -> None:
        if self.generations < 1 or self.individuals < 2 or self.bits < 2:
            raise ParameterError("ga", "needs generations >= 1, individuals >= 2, bits >= 2")
        if not 0 < self.generation_gap <= 1 or not 0 <= self.crossover <= 1:
            raise ParameterError("ga", "generation_gap in (0, 1], crossover in [0, 1]")

    @property
    def offspring(self) -> int:
        return max(math.floor(self.individuals * self.generation_gap + 0.5), 2)

    def budget(self, dim: int) -> int:
        return self.individuals + self.generations * self.offspring

    def _decode(self, chrom: np.ndarray, dim: int) -> np.ndarray:
        weights = 2.0 ** -np.arange(1, self.bits + 1)
        bits = chrom.reshape(chrom.shape[0], dim, self.bits)
        scale = 1.0 / (1.0 - 2.0**-self.bits)  # all ones decodes to the upper bound
        return (bits @ weights) * scale

    @staticmethod
    def _ranking(objective: np.ndarray, pressure: float = 2.0) -> np.ndarray:
        n = objective.size
        order = np.argsort(-objective, kind="stable")  # worst first
        fit = np.empty(n)
        fit[order] = 2.0 - pressure + 2.0 * (pressure - 1.0) * np.arange(n) / (n - 1)
        return fit

    @staticmethod
    def _sus(fitness: np.ndarray, n_select: int, rng: np.random.Generator) -> np.ndarray:
        cum = np.cumsum(fitness)
        step = cum[-1] / n_select
        pointers = rng.random() * step + step * np.arange(n_select)
        chosen = np.searchsorted(cum, pointers, side="right")
        return rng.permutation(np.minimum(chosen, fitness.size - 1))

    def minimize(self, evaluate, dim: int, rng: np.random.Generator) -> GlobalResult:
        length = dim * self.bits
        chrom = rng.integers(0, 2, size=(self.individuals, length), dtype=np.int8)
        obj = evaluate(self._decode(chrom, dim))
        history = [(self.individuals, float(obj.min()))]
        p_bit = self.mutation_probability / length
        for _ in range(self.generations):
            parents = chrom[self._sus(self._ranking(obj), self.offspring, rng)]
            kids = parents.copy()
            for i in range(0, self.offspring - 1, 2):
                if rng.random() < self.crossover:
                    cut = int(rng.integers(1, length))
                    kids[i, cut:], kids[i + 1, cut:] = parents[i + 1, cut:], parents[i, cut:]
            flips = rng.random(kids.shape) < p_bit
            kids = np.where(flips, 1 - kids, kids).astype(np.int8)
            kid_obj = evaluate(self._decode(kids, dim))
            worst = np.argsort(-obj, kind="stable")[: self.offspring]
            chrom[worst], obj[worst] = kids, kid_obj
            history.append((history[-1][0] + self.offspring, float(obj.min())))
        best = int(np.argmin(obj))
        return GlobalResult(
            u=self._decode(chrom[best : best + 1], dim)[0],
            fun=float(obj[best]),
            n_evaluations=self.budget(dim),
            history=np.array(history),
            message=f"{self.generations} generations",
        )


@dataclass(frozen=True)
class PopulationGA(GeneticAlgorithm):
    """The thesis' genetic algorithm with the population five parameters need.

    Everything as :class:`GeneticAlgorithm` (Table 4.2's generation gap, mutation and
    crossover) but 100 individuals for 50 generations (``100 + 50 * 80 = 4100``
    evaluations). Table 4.2's 10 individuals lose their diversity within a few generations
    (linear ranking, stochastic universal sampling and the reinsertion of 8 offspring
    leave copies of the best two), after which only mutation moves the population: the
    search stays in the basin it first fell into. More generations do not help, more
    individuals do (``docs/identification.md``, ``tests/test_identify_bristle.py``).
    """

    generations: int = 50
    individuals: int = 100
    name: ClassVar[str] = "ga-100"


@dataclass(frozen=True)
class DifferentialEvolution:
    """Differential evolution (:func:`scipy.optimize.differential_evolution`).

    ``popsize * dim`` individuals (Latin hypercube start), strategy
    ``best1bin`` with dithered mutation, at most ``maxiter`` generations, stopped
    when the population's spread of ``W`` falls below ``tol`` times its mean.
    scipy's own polish is off (the identification polishes with
    least squares on the residual vector instead).
    """

    popsize: int = 10
    maxiter: int = 60
    tol: float = 0.003
    mutation: tuple[float, float] = (0.5, 1.0)
    recombination: float = 0.7
    strategy: str = "best1bin"
    name: ClassVar[str] = "de"

    def budget(self, dim: int) -> int:
        return (self.maxiter + 1) * self.popsize * dim

    def minimize(self, evaluate, dim: int, rng: np.random.Generator) -> GlobalResult:

        history: list[tuple[int, float]] = []

        def batch(x):  # scipy's vectorized layout: x is (dim, S)
            return evaluate(np.asarray(x).T)

        def callback(intermediate_result):
            done = getattr(evaluate, "n_evaluations", intermediate_result.nfev)
            history.append((int(done), float(intermediate_result.fun)))

        res = differential_evolution(
            batch,
            [(0.0, 1.0)] * dim,
            strategy=self.strategy,
            maxiter=self.maxiter,
            popsize=self.popsize,
            tol=self.tol,
            mutation=self.mutation,
            recombination=self.recombination,
            rng=rng,
            callback=callback,
            polish=False,
            init="latinhypercube",
            updating="deferred",
            vectorized=True,
        )
        return GlobalResult(
            u=np.asarray(res.x, dtype=float),
            fun=float(res.fun),
            n_evaluations=int(getattr(evaluate, "n_evaluations", res.nfev)),
            history=np.array(history) if history else np.empty((0, 2)),
            message=str(res.message),
        )


@dataclass(frozen=True)
class CMAES:
    """CMA-ES (Hansen's ``cma`` package) in the unit cube, with bound handling.

    Starts from the cube's centre with step ``sigma``; population ``popsize``
    (default ``4 + 3 ln(dim)``, rounded up to an even number for the workers);
    stops after ``max_evaluations`` or when ``W`` changes by less than ``tolfun``.
    """

    sigma: float = 0.3
    popsize: int | None = None
    max_evaluations: int = 3000
    tolfun: float = 1e-6
    name: ClassVar[str] = "cma"

    def budget(self, dim: int) -> int:
        return self.max_evaluations

    def minimize(self, evaluate, dim: int, rng: np.random.Generator) -> GlobalResult:
        import cma

        popsize = self.popsize or 2 * math.ceil((4 + 3 * math.log(dim)) / 2)
        seed = int(rng.integers(1, 2**31 - 1))  # cma reads 0 as "seed from the clock"
        options = {
            "bounds": [0.0, 1.0],
            "seed": seed,
            "popsize": popsize,
            "maxfevals": self.max_evaluations,
            "tolfun": self.tolfun,
            "verbose": -9,
            "verb_log": 0,
            "verb_disp": 0,
        }
        state = np.random.get_state()  # noqa: NPY002 - cma seeds numpy's global generator: restore it after
        history: list[tuple[int, float]] = []
        try:
            with warnings.catch_warnings():
                warnings.filterwarnings("ignore", module="cma")
                es = cma.CMAEvolutionStrategy(np.full(dim, 0.5), self.sigma, options)
                n = 0
                best_u, best_f = np.full(dim, 0.5), math.inf
                while not es.stop():
                    pop = np.array(es.ask())
                    f = evaluate(np.clip(pop, 0.0, 1.0))
                    es.tell(list(pop), list(f))
                    n += len(pop)
                    i = int(np.argmin(f))
                    if f[i] < best_f:
                        best_f, best_u = float(f[i]), np.clip(pop[i], 0.0, 1.0)
                    history.append((n, best_f))
                message = ", ".join(f"{k}={v}" for k, v in es.stop().items())
        finally:
            np.random.set_state(state)  # noqa: NPY002
        return GlobalResult(best_u, best_f, n, np.array(history), message)


#: The global methods by name (``--method``).
METHODS: dict[str, type] = {
    "de": DifferentialEvolution,
    "cma": CMAES,
    "ga": GeneticAlgorithm,
    "ga-100": PopulationGA,
}


def with_budget(method, evaluations: int, dim: int = len(PARAMETERS)):
    """The same method with its global search capped at about ``evaluations`` simulations.

    Differential evolution: ``maxiter``; CMA-ES: ``max_evaluations``; the GA: ``generations``.
    """
    algo = _method(method)
    n = int(evaluations)
    if n < 1:
        raise ParameterError("max-evaluations", f"must be >= 1, got {evaluations}")
    if isinstance(algo, DifferentialEvolution):
        return dataclasses.replace(algo, maxiter=max(1, n // (algo.popsize * dim) - 1))
    if isinstance(algo, CMAES):
        return dataclasses.replace(algo, max_evaluations=n)
    if isinstance(algo, GeneticAlgorithm):
        return dataclasses.replace(
            algo, generations=max(1, (n - algo.individuals) // algo.offspring)
        )
    raise ParameterError("method", f"cannot cap the budget of {algo!r}")


def _method(method) -> GeneticAlgorithm | DifferentialEvolution | CMAES:
    if isinstance(method, str):
        if method not in METHODS:
            raise ParameterError(
                "method", f"unknown method {method!r}; allowed: {', '.join(METHODS)}"
            )
        return METHODS[method]()
    if not hasattr(method, "minimize") or not hasattr(method, "budget"):
        raise ParameterError("method", f"expected a name or a method object, got {method!r}")
    return method
