"""Design against creep groan: shaft damping (thesis 6.2), a risk figure, parameter sweeps.

Risk figure. The thesis judges a countermeasure by how much of the map of creep groan it
clears: "the area of regions II and III is decreased ... damping materials reduce the risk
of creep groan generation" (6.2, Fig. 6.9). :func:`groan_risk` makes that a number: the area
of regions II + III [rad/s x bar] inside an operating envelope (a speed x load rectangle or
any polygon), and its fraction of the envelope. Each map cell stands for the rectangle
between the midpoints to its neighbours (clipped to the grid's extent); the area is the
exact overlap of those rectangles with the envelope, region by region, so the figure is
exact for the gridded map and converges with the grid as the boundary's length times half a
cell.

* :func:`compare_variants`: maps of several brake variants on one grid, overlaid
  (Fig. 6.9), their risk and its change against the first (the baseline), and the critical
  speeds at a given pressure (Fig. 6.11: ``Omega_c23`` from the eigenvalues, ``Omega_c12``
  from the stick-slip cycle search);
* :func:`damping_study`: the same for shaft damping values (2 and 2.5 N m s in the thesis);
* :func:`parameter_sweep`: any model parameter, addressed as a model-file key
  (``shaft.damping``, ``friction.mu_static``, ``pad.stiffness``, ``friction.bristle_damping``,
  ``modes[0].damping``, ... and ``friction.mu_difference`` for ``mu_s - mu_d`` at fixed
  ``mu_d``), each variant built through the model file (same validation and errors as
  ``--set``), ranked by the risk figure (table, tornado picture).

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

from creepgroan.countermeasures.design.envelope import DERIVED_KEYS, Envelope, GroanRisk, groan_risk
from creepgroan.countermeasures.design.sweeps import parameter_sweep, parse_variations, sweep_table
from creepgroan.countermeasures.design.variants import (
    compare_variants,
    critical_speeds,
    damping_study,
    damping_summary,
    parameter_value,
    variant,
)

__all__ = [
    "DERIVED_KEYS",
    "Envelope",
    "GroanRisk",
    "compare_variants",
    "critical_speeds",
    "damping_study",
    "damping_summary",
    "groan_risk",
    "parameter_sweep",
    "parameter_value",
    "parse_variations",
    "sweep_table",
    "variant",
]
