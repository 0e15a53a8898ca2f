"""Continuation of periodic orbits: from the Hopf point through grazing to the fold.

* :mod:`.family`: the one-parameter family of systems (speed, pressure, normal force,
  or a model-file key);
* :mod:`.orbit`: periodic orbits by shooting over a period mesh, monodromy matrix and
  Floquet multipliers;
* :mod:`.driver`: pseudo-arclength continuation from the Hopf point;
* :mod:`.events`: folds, period doubling, torus and grazing from test functions;
* :mod:`.result`: :class:`Branch` (``summary()``, ``to_dataset()``, ``plot()``);
* :mod:`.api`: :func:`continuation`, the library face of ``creepgroan continuation``;
* :mod:`.twoparam`: the I/II (fold) and II/III (Hopf) boundary curves over the speed.
* :mod:`.switch_orbit`, :mod:`.switch_family`: stick-slip orbits of the set-valued laws
  (Coulomb, Stribeck) through their events, saltation matrices, their branch and its fold.
"""

from creepgroan.analysis.continuation.api import continuation
from creepgroan.analysis.continuation.driver import ContinuationSettings
from creepgroan.analysis.continuation.family import Family
from creepgroan.analysis.continuation.orbit import Orbit
from creepgroan.analysis.continuation.result import Branch
from creepgroan.analysis.continuation.twoparam import (
    BoundaryCurve,
    boundary_curve,
    continuation_boundaries,
)

__all__ = [
    "BoundaryCurve",
    "Branch",
    "ContinuationSettings",
    "Family",
    "Orbit",
    "boundary_curve",
    "continuation",
    "continuation_boundaries",
]
